"""Typed errors of the experiment layer."""

from __future__ import annotations


class ConfigError(ValueError):
    """An experiment that cannot run as asked: a bad option, config value or scenario combination.

    The message is one line that names the option or key and the value. It subclasses ValueError, so callers
    that caught ValueError keep working.
    """
