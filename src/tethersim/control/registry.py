"""The registries of tension laws and attitude controllers, by name.

A law's file registers its classes with ``@register_law`` (a controller's with
``@register_controller``); :mod:`tethersim.control` imports every law's file, so importing
any part of :mod:`tethersim.control` fills the registries. What lists laws or controllers
(the scenario tables, ``tethersim info``, the provenance of a result, the registry-driven
tests) reads :data:`LAWS` and :data:`ATTITUDE_CONTROLLERS`, and asks each class through the
hooks of :mod:`tethersim.control.base`: adding a law is one file and its registry entry
(docs/laws.md).

This module imports only the base classes: a law's file imports it and them, and nothing
here imports a law (no import circle). :class:`~tethersim.control.tension.CallableTension`,
the adapter of a Python function, is not registered: it is no law with values, a scenario
cannot write it and it runs on one engine only.
"""

from __future__ import annotations

from typing import TypeVar

from tethersim.control.base import AttitudeControl, TensionLaw

__all__ = [
    "ATTITUDE_CONTROLLERS",
    "LAWS",
    "RegistryError",
    "generation",
    "register_controller",
    "register_law",
    "unregister_controller",
    "unregister_law",
]

#: Registered laws by name (``TensionLaw.name``), in the order they were registered.
LAWS: dict[str, type[TensionLaw]] = {}
#: Registered attitude controllers by scenario name (``AttitudeControl.name``).
ATTITUDE_CONTROLLERS: dict[str, type[AttitudeControl]] = {}

_generation = 0

L = TypeVar("L", bound=type[TensionLaw])
C = TypeVar("C", bound=type[AttitudeControl])


class RegistryError(ValueError):
    """A class that cannot be registered (not a law or controller, no name, a name taken)."""


def generation() -> int:
    """A number that changes whenever a registry changes (for the tables built from them)."""
    return _generation


def _register(registry: dict, cls: type, base: type, what: str) -> None:
    global _generation
    if not (isinstance(cls, type) and issubclass(cls, base)):
        raise RegistryError(f"{cls!r}: not a subclass of {base.__name__}, cannot be registered as {what}")
    name = cls.__dict__.get("name")
    if not isinstance(name, str) or not name.isidentifier():
        raise RegistryError(f"{cls.__qualname__}.name = {name!r}: a registered {what} needs a name of its own "
                            "(a Python identifier, the name scenario files use)")
    if name in registry and registry[name] is not cls:
        taken = registry[name]
        raise RegistryError(f"{cls.__qualname__}.name = {name!r}: the name of {taken.__module__}."
                            f"{taken.__qualname__} already")
    registry[name] = cls
    _generation += 1


def _unregister(registry: dict, cls: type) -> None:
    global _generation
    name = cls.__dict__.get("name")
    if registry.get(name) is cls:
        del registry[name]
        _generation += 1


def register_law(cls: L) -> L:
    """Class decorator: register a tension law or length programme under its ``name``.

    Raises
    ------
    RegistryError
        If the class is not a :class:`TensionLaw`, has no name of its own, or another class
        has its name.
    """
    _register(LAWS, cls, TensionLaw, "a tension law")
    return cls


def unregister_law(cls: type[TensionLaw]) -> None:
    """Remove a registered law (a no-op if it is not registered); for tests and plug-ins."""
    _unregister(LAWS, cls)


def register_controller(cls: C) -> C:
    """Class decorator: register an attitude controller under its ``name``.

    Raises
    ------
    RegistryError
        As :func:`register_law`.
    """
    _register(ATTITUDE_CONTROLLERS, cls, AttitudeControl, "an attitude controller")
    return cls


def unregister_controller(cls: type[AttitudeControl]) -> None:
    """Remove a registered controller (a no-op if it is not registered)."""
    _unregister(ATTITUDE_CONTROLLERS, cls)
