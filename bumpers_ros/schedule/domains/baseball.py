"""The ``baseball`` domain: designing a double play (seed section 6.3.2).

Resources: each fielder's position (``player:<name>``, with a time-stamp) and the ball (on
the ground at a spot, or held by a fielder). Fielders move at ``run_speed`` in parallel; the
time-stamps (Table 3.2) credit a fielder with the time since he was last required, so the
pitcher can be running to first while the first-baseman chases the ball (6.3.2). The ball
travels by throws at ``throw_speed``. A task's state object picks the fielder who can be in
position soonest: ``field`` needs a fielder where the ball is; ``force`` and ``tag`` need a
fielder with the ball on a base.
"""

import math
from typing import Mapping, Optional, Tuple

from bumpers_ros.schedule.resources import Domain, StateObject, Transition, World

KEYS = ('bases', 'players', 'run_speed', 'throw_speed')
TASK_KEYS = ('action', 'base')
ACTIONS = ('field', 'force', 'tag')


def _dist(a, b) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


class Play(StateObject):
    """Field the ball, or get the ball and a fielder onto a base."""

    def __init__(self, action: str, base: Optional[str] = None,
                 spot: Optional[Tuple[float, float]] = None):
        super().__init__({'ball': f'held at {base}' if base else 'fielded'})
        self.action, self.base, self.spot = action, base, spot

    def _options(self, world: World, time: float, domain):
        """(delay, player arrival, player, ball delay) for every fielder."""
        ball = world.get('ball')                      # ('ground', xy) | ('held', player)
        out = []
        for name in domain.players:
            key = f'player:{name}'
            pos = world.get(key)
            credit = max(0.0, time - world.stamp(key, domain.t0))
            if self.action == 'field':
                if ball[0] != 'ground':
                    return []
                target, ball_delay = ball[1], 0.0
            else:
                if ball[0] != 'held':
                    return []
                target = self.spot
                holder = ball[1]
                holder_pos = world.get(f'player:{holder}')
                ball_delay = None if holder == name else \
                    _dist(holder_pos, target) / domain.throw_speed
            run = max(0.0, _dist(pos, target) / domain.run_speed - credit)
            delay = run if ball_delay is None else max(run, ball_delay)
            out.append((delay, run, name, ball_delay))
        return out

    def delay(self, world: World, time: float, domain) -> Optional[Transition]:
        options = self._options(world, time, domain)
        if not options:
            return None
        delay, run, name, ball_delay = min(options)
        where = self.base or 'the ball'
        if self.action == 'field':
            plan = f'{name} runs to the ball'
        elif ball_delay is None:
            plan = f'{name} carries the ball to {where}'
        else:
            holder = world.get('ball')[1]
            plan = f'{holder} throws to {name} covering {where}'
        return Transition(delay, delay, plan, {'player': name, 'run': round(run, 6),
                                               'throw': None if ball_delay is None
                                               else round(ball_delay, 6)})

    def optimistic(self, world: World, domain) -> float:
        return 0.0

    def update(self, world, start, end, transition, domain):
        name = transition.detail['player']
        spot = world.get('ball')[1] if self.action == 'field' else self.spot
        return world.evolve({f'player:{name}': tuple(spot), 'ball': ('held', name)},
                            {f'player:{name}': end})


class BaseballDomain(Domain):
    """Fielders, bases and the ball."""

    name = 'baseball'

    def __init__(self, players, bases, ball, run_speed, throw_speed, t0):
        values = {f'player:{n}': tuple(p) for n, p in players.items()}
        values['ball'] = ('ground', tuple(ball))
        super().__init__(World(values, {f'player:{n}': t0 for n in players}))
        self.players, self.bases = list(players), dict(bases)
        self.run_speed, self.throw_speed, self.t0 = run_speed, throw_speed, t0

    def tour_time(self, world, time, tasks) -> float:
        """Fielders act in parallel: the ready tasks' RTT is the slowest of their delays."""
        found = [t.state.delay(world, time, self) for t in tasks]
        return max((f.lower for f in found if f is not None), default=0.0)

    def step_detail(self, task, record):
        """Who did it."""
        return {'player': record.transition.detail.get('player'),
                'base': task.state.base or ''}

    def describe_world(self, world: World) -> str:
        ball = world.get('ball')
        return f'ball {ball[0]} {ball[1]}; ' + ', '.join(
            f'{n} at ({world.get("player:" + n)[0]:.0f}, {world.get("player:" + n)[1]:.0f})'
            for n in self.players)


def _point(v) -> bool:
    return (isinstance(v, (list, tuple)) and len(v) == 2
            and all(not isinstance(c, bool) and isinstance(c, (int, float))
                    and math.isfinite(c) for c in v))


def build(doc: Mapping, start: Mapping, fail) -> BaseballDomain:
    """Return the domain from a problem document."""
    for key in ('players', 'bases'):
        table = doc.get(key)
        if not isinstance(table, Mapping) or not table:
            fail(key, 'must be a mapping of name: [x, y] (feet)')
        for name, xy in table.items():
            if not _point(xy):
                fail(f'{key}.{name}', f'must be [x, y], got {xy!r}')
    ball = start.get('ball')
    if not _point(ball):
        fail('start.ball', f'must be the [x, y] where the ball is fielded, got {ball!r}')
    speeds = []
    for key, default in (('run_speed', 25.0), ('throw_speed', 110.0)):
        v = doc.get(key, default)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
            fail(key, f'must be a positive speed (ft/s), got {v!r}')
        speeds.append(float(v))
    return BaseballDomain(doc['players'], doc['bases'], ball, speeds[0], speeds[1],
                          float(start.get('time', 0.0)))


def state(task: Mapping, domain: BaseballDomain, fail) -> Play:
    """Return a play: field, or force / tag at a base."""
    action = task.get('action')
    if action not in ACTIONS:
        fail('action', f'must be one of {", ".join(ACTIONS)}, got {action!r}')
    if action == 'field':
        return Play('field')
    base = task.get('base')
    if not isinstance(base, str) or base not in domain.bases:
        fail('base', f'unknown base {base!r} (known: {", ".join(domain.bases)})')
    return Play(action, base, tuple(domain.bases[base]))
