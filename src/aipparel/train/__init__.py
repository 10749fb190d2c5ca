"""Training: the configuration (:mod:`aipparel.train.config`) of ``aipparel train``."""

from aipparel.train.config import ConfigError, TrainConfig, load_config

__all__ = ["ConfigError", "TrainConfig", "load_config"]
