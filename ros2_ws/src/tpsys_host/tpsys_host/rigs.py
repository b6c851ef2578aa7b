"""Rig parameter files and scenarios installed with tpsys_host, and how to read them.

A rig file is a ROS 2 parameters YAML file with sections for ``/**`` (every node),
``/**/plant`` (the rig's truth) and ``/**/servo`` (the controller's belief).  The ROS
nodes read it with ``--params-file``; :func:`load_rig` reads it the same way for the
in-process loop and rejects names that no node declares (ROS would ignore a typo).

An as-built rig, ``<rig>_as_built.yaml``, is an overlay: it holds only what the rig as
the thesis measured it has on top of ``<rig>.yaml`` beside it, and the nodes read both,
in that order (``--params-file air_y.yaml --params-file air_y_as_built.yaml``).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path

from ywagon_common.loop_config import LoopConfig
from ywagon_common.parameters import (
    FileSyntaxError,
    ParameterError,
    build_config,
    load_yaml,
    parameter_fields,
    parameters_from_document,
)
from tpsys_host.scenario import PlannedCommand, Scenario, ScenarioError
from ywagon_plant.config import PlantConfig, PlantLoopConfig
from ywagon_servo.config import ServoConfig, ServoLoopConfig
from ywagon_servo.planner import KinematicState
from ywagon_servo.servo_core import CommandRejected, MoveChecker

RIGS = ('air_y', 'ball_y', 'x_axis', 'air_y_as_built', 'ball_y_as_built')
#: The name ending of an overlay on the rig file of the name without it.
AS_BUILT_SUFFIX = '_as_built'
DEFAULT_RIG = 'air_y'
DEFAULT_SCENARIO = 'default'

#: Parameters ROS itself declares on every node.
_ROS_PARAMETERS = {'use_sim_time', 'start_type_description_service'}


def share_directory() -> Path:
    """The installed share directory of tpsys_host (the source tree when not installed)."""
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

        try:
            return Path(get_package_share_directory('tpsys_host'))
        except PackageNotFoundError:
            pass
    except ImportError:
        pass
    return Path(__file__).resolve().parent.parent


def _resolve(name_or_path: str, folder: str) -> Path:
    candidate = Path(name_or_path)
    if candidate.suffix in ('.yaml', '.yml') or candidate.exists():
        if not candidate.is_file():
            raise FileNotFoundError(f'no such file: {candidate}')
        return candidate.resolve()
    installed = share_directory() / folder / f'{name_or_path}.yaml'
    if not installed.is_file():
        known = sorted(p.stem for p in (share_directory() / folder).glob('*.yaml'))
        raise FileNotFoundError(f'unknown {folder[:-1]} {name_or_path!r}; known: {known}')
    return installed


def rig_file(name_or_path: str) -> Path:
    """Path of a rig file: an installed rig name (air_y, ball_y, x_axis) or a path."""
    return _resolve(name_or_path, 'rigs')


def rig_files(name_or_path: str | Path) -> list[Path]:
    """The parameter files of a rig in the order the nodes read them: the file itself, or
    for an as-built overlay the rig file it overlays (beside it) and then the overlay."""
    path = rig_file(str(name_or_path))
    if path.stem.endswith(AS_BUILT_SUFFIX):
        base = path.with_name(path.stem[: -len(AS_BUILT_SUFFIX)] + path.suffix)
        if not base.is_file():
            raise FileNotFoundError(f'{path} overlays {base}, which does not exist')
        return [base, path]
    return [path]


def merged_documents(documents: list[dict]) -> dict:
    """ROS parameter documents as one: later files' values win, section by section."""
    merged: dict = {}
    for document in documents:
        for section, content in document.items():
            values = (content or {}).get('ros__parameters', {}) or {}
            merged.setdefault(section, {'ros__parameters': {}})['ros__parameters'].update(values)
    return merged


def rig_document(path: str | Path, extra: tuple[Path, ...] = ()) -> dict:
    """The parameters document of a rig file, merged with what it overlays (rig_files)
    and then with further parameter files (extra, in order: e.g. an identified servo
    belief)."""
    documents = []
    for part in [*rig_files(path), *extra]:
        document = load_yaml(part) or {}
        if not isinstance(document, dict):
            raise FileSyntaxError(f'{part}: a rig file must be a YAML mapping of node sections')
        documents.append(document)
    return merged_documents(documents)


def scenario_file(name_or_path: str) -> Path:
    """Path of a scenario file: an installed scenario name or a path."""
    return _resolve(name_or_path, 'scenarios')


def _names(*config_classes: type) -> set[str]:
    return {name for cls in config_classes for name, _, _ in parameter_fields(cls)}


@dataclass(frozen=True)
class Rig:
    """The configurations the plant and servo nodes build from one rig file."""

    plant: PlantConfig
    plant_loop: PlantLoopConfig
    servo: ServoConfig
    servo_loop: ServoLoopConfig
    loop: LoopConfig


def load_rig(path: str | Path, namespace: str = '/ywagon', extra: tuple[Path, ...] = ()) -> Rig:
    """Read a rig file (with what it overlays, then the extra parameter files) as the
    plant and servo nodes in ``namespace`` would.

    Raises ParameterError for a name that neither node declares, or a bad value.
    """
    return rig_from_document(rig_document(path, extra), str(path), namespace)


def rig_from_document(document: dict, source: str, namespace: str = '/ywagon') -> Rig:
    """A rig from a loaded rig file (source names it in errors); see load_rig."""
    plant_values = parameters_from_document(document, f'{namespace}/plant')
    servo_values = parameters_from_document(document, f'{namespace}/servo')
    for node, values, known in (
        ('plant', plant_values, _names(PlantConfig, PlantLoopConfig, LoopConfig)),
        ('servo', servo_values, _names(ServoConfig, ServoLoopConfig, LoopConfig)),
    ):
        unknown = sorted(set(values) - known - _ROS_PARAMETERS)
        if unknown:
            raise ParameterError(
                unknown[0], values[unknown[0]], f'not a parameter of the {node} node ({source})'
            )

    def subset(cls: type, values: dict) -> object:
        names = {f.name for f in fields(cls)}
        return build_config(cls, {k: v for k, v in values.items() if k in names})

    return Rig(
        plant=subset(PlantConfig, plant_values),
        plant_loop=subset(PlantLoopConfig, plant_values),
        servo=subset(ServoConfig, servo_values),
        servo_loop=subset(ServoLoopConfig, servo_values),
        loop=subset(LoopConfig, servo_values),
    )


def rig_for_scenario(rig: Rig, scenario: Scenario) -> Rig:
    """The rig with the parameter values the scenario sets (its plant and servo sections).

    Raises ScenarioError naming a parameter the node does not have or a bad value.
    """
    changed = {}
    for node, values, config in (
        ('plant', scenario.plant, rig.plant),
        ('servo', scenario.servo, rig.servo),
    ):
        if not values:
            continue
        try:
            changed[node] = build_config(type(config), {**asdict(config), **dict(values)})
        except ParameterError as err:
            raise ScenarioError(f"scenario '{scenario.name}', {node}: {err}") from err
    return replace(rig, **changed)


def scenario_parameters_document(rig: Rig, scenario: Scenario) -> dict:
    """A ROS parameters document with the values the scenario sets, per node (for a second
    --params-file after the rig's), typed as the nodes declare them.

    rig: the rig with the scenario's values applied (rig_for_scenario).
    """
    document = {}
    for node, values, config in (
        ('plant', scenario.plant, rig.plant),
        ('servo', scenario.servo, rig.servo),
    ):
        if values:
            document[f'/**/{node}'] = {
                'ros__parameters': {
                    name: list(value) if isinstance(value, tuple) else value
                    for name, value in asdict(config).items()
                    if name in dict(values)
                }
            }
    return document


def check_scenario_on_rig(scenario: Scenario, rig: Rig) -> None:
    """Raise ScenarioError, before anything runs, for a scenario the rig cannot carry out:
    a fault it cannot have (an air-supply loss without air bearings: the plant would
    ignore it), or a move its servo would refuse -- a target or window outside the
    travel, a reversed cat-ear window, limits that make the move infeasible or longer
    than max_move_duration -- each planned from rest at the previous target, as the
    scenario runs them."""
    if not rig.plant.air_bearings and any(f.fault == 'air_pressure_loss' for f in scenario.faults):
        raise ScenarioError(
            f"scenario '{scenario.name}' cuts the air supply, but the rig "
            'has no air bearings (air_bearings is false)'
        )
    checker = MoveChecker.of(rig.servo)
    position = rig.plant.initial_position
    for index, move in enumerate(scenario.moves, 1):
        target = move.target_from(position)
        request = PlannedCommand(index, target, 0, move).request()
        try:
            profile = checker.check_fields(request)
            limits, _ = checker.limits_for(request, profile)
            checker.plan(request, profile, KinematicState(position), limits)
        except CommandRejected as rejected:
            raise ScenarioError(
                f"scenario '{scenario.name}', move {index}: {rejected.message}"
            ) from rejected
        position = target
