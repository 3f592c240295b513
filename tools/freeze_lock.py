"""Write the pinned lock from `pip freeze` (stdin) to stdout.

The ROS 2 wheels carry the dist-info of the ROS package they wrap (the wheel
ros-std-msgs installs a second distribution std_msgs); those inner names are
not on the package index, so each name whose ``ros-`` twin is also frozen is
dropped, as are editable and local installs.
"""
import re
import sys

lines = [ln.strip() for ln in sys.stdin if ln.strip() and not ln.startswith(('-e', '#'))]
lines = [ln for ln in lines if ' @ ' not in ln]


def norm(name: str) -> str:
    return re.sub(r'[-_.]+', '-', name).lower()


names = {norm(ln.split('==')[0]) for ln in lines}
for ln in lines:
    name = norm(ln.split('==')[0])
    if not name.startswith('ros-') and 'ros-' + name in names:
        continue
    print(ln)
