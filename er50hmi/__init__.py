"""er50hmi: HMI and motion controller for the EFORT ER50 robot."""

__version__ = "0.1.0"
