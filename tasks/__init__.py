"""Tasks: one definition each (``TaskSpec``), run through several physics backends."""

from tasks.env import BatchedEnv, EnvState, StepResult, make_env
from tasks.registry import REGISTRY, UnknownChoiceError, available_tasks, choose, get_task
from tasks.spec import BACKENDS, TaskSpec

__all__ = ["BACKENDS", "REGISTRY", "BatchedEnv", "EnvState", "StepResult", "TaskSpec",
           "UnknownChoiceError", "available_tasks", "choose", "get_task", "make_env"]
