"""The Robot Interpreter (seed sections 1.3.2, 2.6.1, 4.6, 5.4): program, compiler, executor.

ROS-free; the ``robot_interpreter`` node (bumpers_ros.nodes.robot_interpreter) wraps it. See
docs/interpreter.md for the instruction set and how a program runs.
"""

from bumpers_ros.interpret.compiler import compile_schedule, CompileError, SCHEDULE_SCHEMA
from bumpers_ros.interpret.executor import Executor, Outcome, Reading, RobotLimits
from bumpers_ros.interpret.program import Instruction, Loop, Program, ProgramError

__all__ = ['compile_schedule', 'CompileError', 'SCHEDULE_SCHEMA', 'Executor', 'Outcome',
           'Reading', 'RobotLimits', 'Instruction', 'Loop', 'Program', 'ProgramError']
