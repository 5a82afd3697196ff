"""Closed-loop reference vehicle (MuJoCo) driven through the tire model; no ROS here."""
