"""Parameter specifications shared by the pure cores and the ROS nodes (no rclpy here).

A configuration is a frozen dataclass whose fields are declared with :func:`parameter`.
Each field carries a :class:`ParameterSpec` (description, unit, range, choices,
read-only), so the same definition serves the node (which declares ROS parameters with
descriptors from it) and the in-process loop (which reads the same rig YAML file).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

import yaml

ConfigT = TypeVar('ConfigT')


class ParameterError(ValueError):
    """A parameter value is not allowed; the message names the parameter, value and rule."""

    def __init__(self, name: str, value: Any, rule: str) -> None:
        super().__init__(f"parameter '{name}' = {value!r}: {rule}")
        self.name = name
        self.value = value
        self.rule = rule


@dataclass(frozen=True)
class ParameterSpec:
    """What a parameter means and which values it may take."""

    description: str
    unit: str = ''
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[str, ...] = ()
    read_only: bool = True
    min_length: int = 0
    max_length: int | None = None

    def describe(self) -> str:
        """Return the description with the unit, for a ROS parameter descriptor."""
        return f'{self.description} [{self.unit}]' if self.unit else self.description

    def allowed(self) -> str:
        """Return the allowed values as text, e.g. '[0.1, 500] kg' or "one of 'a', 'b'"."""
        if self.choices:
            return 'one of ' + ', '.join(repr(c) for c in self.choices)
        low = '-inf' if self.minimum is None else f'{self.minimum:g}'
        high = 'inf' if self.maximum is None else f'{self.maximum:g}'
        text = f'[{low}, {high}]'
        return f'{text} {self.unit}' if self.unit else text


def parameter(
    default: Any,
    description: str,
    *,
    unit: str = '',
    minimum: float | None = None,
    maximum: float | None = None,
    choices: tuple[str, ...] = (),
    read_only: bool = True,
    min_length: int = 0,
    max_length: int | None = None,
) -> Any:
    """Declare a configuration field with its ROS parameter specification.

    Array parameters take a tuple default (of numbers, or of strings); ``minimum`` and
    ``maximum`` then apply to every number and ``min_length``/``max_length`` to the length.
    """
    spec = ParameterSpec(
        description=description,
        unit=unit,
        minimum=minimum,
        maximum=maximum,
        choices=tuple(choices),
        read_only=read_only,
        min_length=min_length,
        max_length=max_length,
    )
    return field(default=default, metadata={'spec': spec})


def parameter_config(cls: type[ConfigT]) -> type[ConfigT]:
    """Make cls a frozen dataclass whose every field is checked against its spec.

    The check runs on construction, before the class's own ``_check()`` (cross-field
    rules), so an invalid configuration cannot exist, however it is built.
    """
    own_check = getattr(cls, '_check', None)

    def __post_init__(self) -> None:
        for name, default, spec in parameter_fields(type(self)):
            object.__setattr__(self, name, coerce_value(name, getattr(self, name), default, spec))
        if own_check is not None:
            own_check(self)

    setattr(cls, '__post_init__', __post_init__)
    return dataclass(frozen=True)(cls)


def parameter_fields(config_cls: type) -> list[tuple[str, Any, ParameterSpec]]:
    """Return (name, default, spec) for every parameter field of a configuration class."""
    result = []
    for item in dataclasses.fields(config_cls):
        spec = item.metadata.get('spec')
        if spec is None:
            raise TypeError(f'{config_cls.__name__}.{item.name} is not declared with parameter()')
        result.append((item.name, item.default, spec))
    return result


def _check_number(name: str, value: Any, spec: ParameterSpec, whole: Any) -> None:
    if isinstance(value, float) and not math.isfinite(value):
        raise ParameterError(name, whole, f'must be finite, allowed {spec.allowed()}')
    if spec.minimum is not None and value < spec.minimum:
        raise ParameterError(name, whole, f'outside the allowed range {spec.allowed()}')
    if spec.maximum is not None and value > spec.maximum:
        raise ParameterError(name, whole, f'outside the allowed range {spec.allowed()}')


def _check_length(name: str, value: Any, spec: ParameterSpec) -> None:
    if len(value) < spec.min_length or (
        spec.max_length is not None and len(value) > spec.max_length
    ):
        most = 'any' if spec.max_length is None else spec.max_length
        raise ParameterError(name, list(value), f'must have {spec.min_length} to {most} elements')


def coerce_value(name: str, value: Any, default: Any, spec: ParameterSpec) -> Any:
    """Convert a value to the type of the default and check it against the spec.

    Integers are accepted for float parameters, lists for tuple parameters.
    Raises ParameterError naming the parameter, the value and the allowed values.
    """
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ParameterError(name, value, 'must be true or false')
        return value
    if isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ParameterError(name, value, f'must be an integer in {spec.allowed()}')
        _check_number(name, value, spec, value)
        return value
    if isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(name, value, f'must be a number in {spec.allowed()}')
        try:
            value = float(value)
        except OverflowError as err:
            raise ParameterError(name, value, f'must be a number in {spec.allowed()}') from err
        _check_number(name, value, spec, value)
        return value
    if isinstance(default, str):
        if not isinstance(value, str):
            raise ParameterError(name, value, 'must be a string')
        if spec.choices and value not in spec.choices:
            raise ParameterError(name, value, f'must be {spec.allowed()}')
        return value
    if isinstance(default, tuple) and default and all(isinstance(d, str) for d in default):
        if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) for v in value):
            raise ParameterError(name, value, 'must be a list of strings')
        _check_length(name, value, spec)
        return tuple(value)
    if isinstance(default, tuple):
        if not isinstance(value, (list, tuple)):
            raise ParameterError(name, value, 'must be a list of numbers')
        _check_length(name, value, spec)
        items = []
        for item in value:
            if isinstance(item, bool) or not isinstance(item, (int, float)):
                raise ParameterError(name, list(value), 'must be a list of numbers')
            item = float(item)
            _check_number(name, item, spec, list(value))
            items.append(item)
        return tuple(items)
    raise TypeError(f'parameter {name}: unsupported default type {type(default).__name__}')


def build_config(
    config_cls: type[ConfigT],
    values: Mapping[str, Any] | None = None,
    *,
    ignore_unknown: bool = False,
) -> ConfigT:
    """Build a validated configuration from parameter values (missing ones: defaults).

    Raises ParameterError for an unknown name (unless ``ignore_unknown``) or a bad value.
    """
    values = dict(values or {})
    fields_ = parameter_fields(config_cls)
    known = {name for name, _, _ in fields_}
    unknown = sorted(set(values) - known)
    if unknown and not ignore_unknown:
        raise ParameterError(
            unknown[0], values[unknown[0]], f'unknown parameter of {config_cls.__name__}'
        )
    kwargs = {
        name: coerce_value(name, values[name], default, spec)
        for name, default, spec in fields_
        if name in values
    }
    return config_cls(**kwargs)


def _flatten(prefix: str, tree: Mapping[str, Any], out: dict[str, Any]) -> None:
    for key, value in tree.items():
        name = f'{prefix}{key}'
        if isinstance(value, Mapping):
            _flatten(name + '.', value, out)
        else:
            out[name] = value


class FileSyntaxError(ValueError):
    """A configuration file that is not valid YAML; the message names file, line, column."""


def load_yaml(path: str | Path) -> Any:
    """The YAML document of a file; FileSyntaxError with the file, line and column of a
    syntax error."""
    with open(path, encoding='utf-8') as stream:
        try:
            return yaml.safe_load(stream)
        except yaml.YAMLError as err:
            mark = getattr(err, 'problem_mark', None)
            where = f'{path}:{mark.line + 1}:{mark.column + 1}' if mark else str(path)
            problem = getattr(err, 'problem', None) or str(err)
            raise FileSyntaxError(f'{where}: not valid YAML: {problem}') from err


def load_parameters_file(path: str | Path, node_fqn: str) -> dict[str, Any]:
    """Read a ROS 2 parameters YAML file the way a node named ``node_fqn`` would.

    Every section that matches the node applies, in the order of the file (a later one
    overrides an earlier one, as rcl does): ``/**``, ``/**/<name>`` (any namespace) and
    the node's fully qualified name, with or without the leading slash.
    Nested keys are joined with dots, as ROS does.
    """
    return parameters_from_document(load_yaml(path) or {}, node_fqn)


def parameters_from_document(document: Mapping[str, Any], node_fqn: str) -> dict[str, Any]:
    """The values a parameters document (a loaded parameters YAML file) gives a node."""
    node_name = node_fqn.rsplit('/', 1)[-1]
    keys = {'/**', '**', f'/**/{node_name}', node_fqn.lstrip('/'), node_fqn}
    values: dict[str, Any] = {}
    for key, entry in document.items():
        if key in keys and isinstance(entry, Mapping):
            _flatten('', entry.get('ros__parameters', {}) or {}, values)
    return values
