"""The plan library (seed 1.4, 2.7.2): TSL specifications indexed by the task they do.

``config/plan_library.yaml`` lists the TSL files (relative to itself), the task index each
route-segment feedback asks for, and the plan settings. Choosing a specification follows
section 2.7.10: the specifications with the segment's index are found, their TRUE
constraints are checked against the plan variables, and the most specific one (the most
TRUE constraints met) is kept; ties go to the one listed first.
"""

from dataclasses import dataclass, field
import math
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Tuple

import yaml

from bumpers_ros.tsl import ExpressionError, load_specs, TaskSpec, TSLError

LIBRARY_KEYS = ('description', 'files', 'index', 'settings')
FEEDBACKS = ('follow_wall', 'track_landmark', 'dead_reckoning')
SETTINGS = {           # name -> (default, low, high): SI plan settings (docs/instantiator.md)
    'deadline_factor': (2.0, 1.0, 100.0),     # route deadline = factor x slowest drive time
    'drift_speed': ('fast', None, None),      # Figure 2.16 bound the wall-check spacing uses
    'look_margin': (0.1, 0.0, 1.0),           # m taken off an opening's width for the look spacing
    'look_lead': (1.0, 0.0, 5.0),             # m the looks start before an opening's window
    'gap_margin': (0.2, 0.0, 2.0),            # m added to each side of a gap in the followed wall
    'stop_band': (0.3, 0.01, 2.0),            # m between max and min stopping distance (Fig 2.15)
    'goal_tolerance': (0.15, 0.01, 1.0),      # m
    'scan_step_deg': (10.0, 1.0, 90.0),       # head step of a landmark scan (Figure 2.13)
    'min_spacing': (0.2, 0.01, 5.0),          # m: observations never closer than this
    'across_gap_max': (2.5, 0.0, 20.0),       # m: wall checks read the looks' wall up to this gap
}


class LibraryError(ValueError):
    """A plan library is malformed; the message names the file, entry and reason."""


@dataclass
class PlanLibrary:
    """The specifications by index, in the library's order, and the plan settings."""

    source: str
    specs: List[TaskSpec]
    index_of: Dict[str, str]
    settings: Dict[str, Any] = field(default_factory=dict)

    def candidates(self, index: str) -> List[TaskSpec]:
        """Return the specifications whose index is ``index`` (2.7.2)."""
        return [s for s in self.specs if s.index == index]

    def spec(self, name: str) -> TaskSpec:
        """Return the specification named ``name``."""
        for s in self.specs:
            if s.name == name:
                return s
        raise KeyError(name)

    def choose(self, index: str, env: Mapping[str, Any],
               functions: Mapping[str, Any]) -> Tuple[Optional[TaskSpec], List[str]]:
        """Choose by 2.7.10: TRUE constraints met, most specific first; return (spec, notes).

        ``notes`` says why each candidate was left out, for the ``no_plan`` event.
        """
        best, best_n, notes = None, -1, []
        for spec in self.candidates(index):
            ok = True
            for e in spec.preconditions():
                try:
                    value = e.evaluate(env, functions)
                except ExpressionError as exc:
                    raise LibraryError(f'{spec.source}:{spec.line}: {spec.name}: TRUE '
                                       f'({e.text}): {exc}') from None
                if not value:
                    notes.append(f'{spec.name}: TRUE ({e.text}) is false')
                    ok = False
                    break
            if ok and len(spec.preconditions()) > best_n:
                best, best_n = spec, len(spec.preconditions())
        if not self.candidates(index):
            notes.append(f'no specification has index {index!r}')
        return best, notes


def load_library(path) -> PlanLibrary:
    """Read and check a plan library file and every TSL file it lists."""
    path = Path(path)
    source = str(path)
    try:
        doc = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise LibraryError(f'{source}: file: cannot be read ({exc.strerror})') from None
    except yaml.YAMLError as exc:
        raise LibraryError(f'{source}: file: not valid YAML ({exc})') from None
    if not isinstance(doc, dict):
        raise LibraryError(f'{source}: file: must be a mapping')
    for key in doc:
        if key not in LIBRARY_KEYS:
            raise LibraryError(f'{source}: {key}: unknown entry (known: '
                               f'{", ".join(LIBRARY_KEYS)})')
    files = doc.get('files')
    if not isinstance(files, list) or not files or not all(isinstance(f, str) for f in files):
        raise LibraryError(f'{source}: files: must be a non-empty list of TSL file names')
    specs: List[TaskSpec] = []
    for name in files:
        try:
            specs.extend(load_specs(path.parent / name))
        except TSLError as exc:
            raise LibraryError(str(exc)) from None
    seen: Dict[str, TaskSpec] = {}
    for s in specs:
        if s.name in seen:
            raise LibraryError(f'{s.source}:{s.line}: name: {s.name!r} is also defined at '
                               f'{seen[s.name].source}:{seen[s.name].line}')
        seen[s.name] = s
    index_of = doc.get('index')
    if not isinstance(index_of, dict):
        raise LibraryError(f'{source}: index: must map {", ".join(FEEDBACKS)} to task indexes')
    for fb in FEEDBACKS + ('goal',):
        idx = index_of.get(fb)
        if not isinstance(idx, str):
            raise LibraryError(f'{source}: index.{fb}: missing (a task index)')
        if not any(s.index == idx for s in specs):
            raise LibraryError(f'{source}: index.{fb}: no specification has index {idx!r}')
    for fb in index_of:
        if fb not in FEEDBACKS + ('goal', 'start'):
            raise LibraryError(f'{source}: index.{fb}: unknown feedback (known: '
                               f'{", ".join(FEEDBACKS + ("goal", "start"))})')
    if 'start' in index_of and not any(s.index == index_of['start'] for s in specs):
        raise LibraryError(f'{source}: index.start: no specification has index '
                           f'{index_of["start"]!r}')
    settings = _settings(doc.get('settings') or {}, source)
    return PlanLibrary(source, specs, dict(index_of), settings)


def _settings(given: Any, source: str) -> Dict[str, Any]:
    if not isinstance(given, dict):
        raise LibraryError(f'{source}: settings: must be a mapping')
    out = {}
    for key, (default, low, high) in SETTINGS.items():
        value = given.get(key, default)
        if low is None:
            if value not in ('slow', 'medium', 'fast'):
                raise LibraryError(f'{source}: settings.{key}: slow, medium or fast, got '
                                   f'{value!r}')
        elif (isinstance(value, bool) or not isinstance(value, (int, float))
              or not math.isfinite(value) or not low <= value <= high):
            raise LibraryError(f'{source}: settings.{key}: a number in [{low}, {high}], got '
                               f'{value!r}')
        out[key] = value
    for key in given:
        if key not in SETTINGS:
            raise LibraryError(f'{source}: settings.{key}: unknown setting (known: '
                               f'{", ".join(SETTINGS)})')
    return out
