# placo ships stubs that disagree with its bindings (HumanoidRobot is a RobotWrapper, …):
# every attribute is Any to the type checker.
from typing import Any

def __getattr__(name: str) -> Any: ...
