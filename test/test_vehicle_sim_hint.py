"""vehicle_sim without MuJoCo (one-line install hint, exit 2); the vehicle package without ROS."""

import subprocess
import sys

CODE = ("import sys; sys.modules['mujoco'] = None; "
        "from pac2002_ros.vehicle_sim import main; sys.exit(main(['--tires', 'inprocess']))")


def test_missing_mujoco_hint():
    p = subprocess.run([sys.executable, '-c', CODE], capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1
    assert "pip install 'pac2002_ros[sim]'" in lines[0]


def test_vehicle_package_imports_without_ros():
    code = ("import sys\n"
            "for m in ('rclpy', 'std_msgs', 'geometry_msgs', 'nav_msgs', 'rosgraph_msgs'):\n"
            "    sys.modules[m] = None\n"
            "import pac2002_ros.vehicle.loop, pac2002_ros.vehicle.reference\n"
            "import pac2002_ros.vehicle_sim\n")
    p = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 0, p.stderr
