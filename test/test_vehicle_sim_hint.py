"""Without MuJoCo, vehicle_sim prints a one-line install hint and exits with 2."""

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
