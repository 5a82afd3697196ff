"""pac2002_ros: a PAC2002 / Magic Formula 5.2 tire model with a ROS 2 node."""

__version__ = '0.1.0'
