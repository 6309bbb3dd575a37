"""The terrain course's report: tables, plots and replay frames from ``hexapod_course`` runs.

:func:`write` puts into a directory:

- ``report.md``: per terrain, the abilities on and off side by side (distance, crossing, speed
  against flat ground, falls, tilt, height over the ground, slip, support), and the goals
  with the measured figure;
- ``summary.md``: one table of every terrain on and off, and the goals (the README's short
  version, with the command);
- ``report.json``: every run's settings and figures, and the flat-ground speeds compared with;
- ``course_<terrain>.png``: tilt from level and body height over the ground under the soles
  along the course, on and off;
- ``frame_<terrain>.png`` and ``replay_<terrain>.gif``: an offscreen MuJoCo replay of the run
  with the abilities on, on its terrain (:func:`hexapod_ros.tools.render.render_replay`).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from hexapod_ros.sim.terrain import Terrain
from hexapod_ros.tools.criteria import tilt_deg
from hexapod_ros.tools.table_format import markdown_table

#: Replay frames per second of sim time, and the frame shown per terrain (fraction of the
#: section: on the up slope, mid-field, at the step's edge).
REPLAY_FPS = 5.0
FRAME_AT = {'ramp': 0.22, 'rough': 0.45, 'step': 0.3}


#: The columns of a course row (:func:`row_cells`), after the terrain in ``summary.md`` and in
#: what ``hexapod_course`` prints.
COLUMNS = ('abilities', 'distance [m]', 'crossed', 'speed over the section [m/s] (of flat)',
           'falls', 'tilt p95 [deg]', 'tilt max [deg]',
           'height over ground [mm] mean (min .. max)', 'slip p95 / max [mm]',
           'fewest feet down', 'ticks with 2 / 3 / 4 / 5 / 6 feet down [%]')


def row_cells(r, flat: float) -> list[str]:
    """The cells of one run under :data:`COLUMNS`: the figures of ``r`` (a ``CourseResult``)
    as text, distances in m, heights and slips in mm, tilts in deg; ``flat``: the flat-ground
    speed over the same section [m/s] (the speed's share of it in brackets; NaN: unknown)."""
    m = r.metrics
    ratio = m.section_speed / flat if math.isfinite(flat) and flat > 0 else math.nan
    return [
        str(r.settings['abilities']),
        f'{m.distance:.2f}',
        'yes' if m.crossed else 'no',
        f'{m.section_speed:.3f} ({100 * ratio:.0f} %)',
        str(m.falls),
        f'{m.tilt_p95_deg:.2f}',
        f'{m.tilt_max_deg:.2f}',
        f'{1e3 * m.height_mean:.0f} ({1e3 * m.height_min:.0f} .. {1e3 * m.height_max:.0f})',
        f'{1e3 * m.slip_p95:.1f} / {1e3 * m.slip_max:.1f}',
        str(m.support_min),
        ' / '.join(f'{100 * s:.0f}' for s in m.support_share[2:]),
    ]


def goal_table(runs, title: str = 'goal') -> str:
    """The markdown table of :func:`goals` (``title``: the first column's)."""
    return markdown_table([title, 'measured', 'met'],
                          [[g, v, 'yes' if ok else 'NO'] for g, v, ok in goals(runs)])


def goals(runs) -> list[tuple[str, str, bool]]:
    """The course's goals with the abilities on: (goal, measured, met)."""
    out = []
    for r, flat in runs:
        if r.settings['abilities'] != 'on':
            continue
        m, kind = r.metrics, r.settings['terrain']
        out.append((f'{kind}: no fall', f'{m.falls} falls, crossed: {m.crossed}',
                    m.falls == 0 and m.crossed))
        ratio = m.section_speed / flat if flat > 0 else math.nan
        out.append((f'{kind}: at least 80 % of flat-ground speed', f'{100 * ratio:.0f} %',
                    bool(ratio >= 0.8)))
        if kind in ('ramp', 'rough'):
            out.append((f'{kind}: tilt from level within 3 deg (95th percentile)',
                        f'{m.tilt_p95_deg:.2f} deg', m.tilt_p95_deg <= 3.0))
    return out


def write(out: str | Path, runs, flats: dict, render: bool = True, command: str = '') -> Path:
    """Write the report of ``runs`` (``(CourseResult, flat section speed)`` pairs, results with
    traces) and the flat runs ``flats`` (label -> CourseResult) into ``out``; ``command``: the
    command line that made it (printed over the tables)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    kinds = list(dict.fromkeys(r.settings['terrain'] for r, _ in runs))
    s0 = runs[0][0].settings
    lines = [
        '# Terrain course (core only: gait, IK and MuJoCo in one process)',
        '',
        f'Tripod at full speed, {s0["gains"]} gains (kp {s0["kp"]:g}, ki {s0["ki"]:g}, kd '
        f'{s0["kd"]:g}), IK load compensation {"on" if s0["load_compensation"] else "off"}. '
        '"on": `adaptive_touchdown` and `level_body`; "off": neither. Measured from the '
        'simulation over the section from the front feet reaching the course to the rear '
        'feet past it (on `step`: the whole robot on the platform); speed against the same '
        'section on flat ground with the same abilities; height = base over the mean terrain '
        'height under the six soles; slip = how far a loaded sole slid per stance.',
        '',
        *([f'Made with `{command}` (deterministic: the same command gives these figures).', '']
          if command else []),
    ]
    for kind in kinds:
        lines += [f'## {Terrain(kind).describe() if kind else kind}', '',
                  *([f'`{command}`', ''] if command else []),
                  markdown_table(COLUMNS, [row_cells(r, f) for r, f in runs
                                           if r.settings['terrain'] == kind])]
        lines += ['', f'![tilt and height on {kind}](course_{kind}.png)', '']
    lines += ['## Goals (abilities on)', '', goal_table(runs)]
    (out / 'report.md').write_text('\n'.join(lines) + '\n')
    summary = [f'Written by `{command}` (core only, deterministic; tripod, {s0["gains"]} gains, '
               f'load compensation {"on" if s0["load_compensation"] else "off"}; plots and '
               'per-terrain tables in its `report.md`):' if command else '', '',
               markdown_table(('terrain', *COLUMNS),
                              [[r.settings['terrain'], *row_cells(r, f)] for r, f in runs]),
               '', goal_table(runs, 'goal (abilities on)')]
    (out / 'summary.md').write_text('\n'.join(summary) + '\n')
    doc = {
        'runs': [{**r.as_dict(), 'flat_section_speed': f} for r, f in runs],
        'flat': {k: v.as_dict() for k, v in flats.items()},
        'goals': [{'goal': g, 'measured': v, 'met': ok} for g, v, ok in goals(runs)],
    }
    (out / 'report.json').write_text(json.dumps(doc, indent=2, default=float))
    for kind in kinds:
        plot(out / f'course_{kind}.png', [r for r, _ in runs if r.settings['terrain'] == kind])
    if render:
        from hexapod_ros.tools import render as rnd

        ok, why = rnd.egl_available()
        if not ok:
            print(f'course report: no replay frames ({why}; {rnd.EGL_HINT})')
        else:
            for r, _ in runs:
                if r.settings['abilities'] == 'on':
                    replay(out, r)
    return out


def plot(path: Path, results) -> None:
    """Tilt from level and height over the ground along the course (base x), one line per
    run."""
    from hexapod_ros.tools.report import pyplot

    plt = pyplot()
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    terrain = None
    for r in results:
        tr = r.trace
        terrain = Terrain(r.settings['terrain'], r.settings['slope_deg'], r.settings['height'],
                          r.settings['seed'])
        under = terrain.height_at(tr.soles[..., 0], tr.soles[..., 1]).mean(axis=1)
        x = tr.xyz[:, 0]
        label = f'abilities {r.settings["abilities"]}'
        ax1.plot(x, tilt_deg(tr.rot), label=label, lw=1)
        ax2.plot(x, 1e3 * (tr.xyz[:, 2] - under), label=label, lw=1)
    x0, x1 = results[0].metrics.section
    for ax in (ax1, ax2):
        ax.axvspan(x0, x1, color='0.9', zorder=0)
        ax.grid(alpha=0.4)
    ax1.axhline(3.0, color='k', ls=':', lw=1, label='goal: 3 deg (95th percentile)')
    ax1.set_ylabel('tilt from level [deg]')
    ax1.legend(fontsize=8)
    xs = np.linspace(*ax2.get_xlim(), 400)
    ax2b = ax2.twinx()
    ax2b.fill_between(xs, 0, 1e3 * terrain.height_at(xs, 0.0), color='tan', alpha=0.35)
    ax2b.set_ylabel('terrain [mm]')
    ax2.set_ylabel('base over the ground [mm]')
    ax2.set_xlabel('base x in the world [m] (shaded: the measured section)')
    fig.suptitle(terrain.describe(), fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def replay(out: Path, r) -> None:
    """``frame_<terrain>.png`` and ``replay_<terrain>.gif`` of a run with a trace."""
    from hexapod_ros.tools import render as rnd

    tr = r.trace
    kind = r.settings['terrain']
    terrain = Terrain(kind, r.settings['slope_deg'], r.settings['height'], r.settings['seed'])
    step = max(1, round(1.0 / (REPLAY_FPS * float(np.median(np.diff(tr.t))))))
    idx = np.arange(0, len(tr.t), step)
    x0, x1 = r.metrics.section
    frame = int(np.argmin(np.abs(tr.xyz[idx, 0] - (x0 + FRAME_AT.get(kind, 0.5) * (x1 - x0)))))
    rnd.render_replay(out / f'replay_{kind}.gif', tr.xyz[idx], tr.quat[idx], tr.q[idx],
                      fps=REPLAY_FPS, frame_path=out / f'frame_{kind}.png', frame_index=frame,
                      distance=1.3, azimuth=125.0, elevation=-20.0, terrain=terrain)
