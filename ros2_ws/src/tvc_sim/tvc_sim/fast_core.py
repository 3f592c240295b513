"""Compiled inner loop of the plant model (``_plant_step.c``), built on first use and loaded with ctypes.

The BDF2 step of :class:`tvc_sim.plant_model.PlantModel` costs about 0.2 ms
per step in Python, so at the required <= 2 ms step the model runs at only
~10x real time; in C a 20 ms period (ten steps and the outputs, one call)
costs about 10 us incompressible and 17 us compressible, and the model runs
at several hundred times real time (bench_sim_model.py).  The C file is a
line-by-line transcription of ``PlantModel._step``/``_solve`` and of the
kinematics, dynamics and hydraulics it calls; test_sim_fast_core.py keeps the
two in agreement to 1e-7.  The library is compiled with the system C compiler
(``$CC`` or ``cc``, which the workspace set-up already requires) into
``$XDG_CACHE_HOME/tvc_sim`` (or the temp directory), keyed by the source's
hash; when no compiler is available :func:`load` returns None and the model
falls back to the Python step.

Parameter array layout (doubles, ``tvc_layout(0)`` of them): joint (0 gimbal,
1 homokinetic), c1, I3, mP lP + mL lL, gravity[3], r_C31 (S)[3], r_C32 (S)[3],
r_C21 (F)[3], r_C22 (F)[3], l_min[2], l_max[2], stop stiffness, stop damping,
bulk modulus, dead + hose volume, A_e, A_c, stroke, p_S, p_T, p_vap (gauge),
Cd sqrt(2/rho), spool radius, port radius, underlap arc, port area factor,
leakage area, null offset, transition pressure^2, F_C, F_S - F_C, 1/v_S,
1/v_delta, viscous, actuated, compressible, supply on, Q_0, G_pump, G_relief,
relief cracking pressure, line resistance, line compliance, seal limit
(:class:`tvc_model.supply.SupplyUnit`), seal leakage conductance
(:class:`tvc_model.seal_leakage.SealLeakage`).  State array (``tvc_layout(1)``):
q[2], qd[2], p[4], previous q[2], qd[2], p[4], previous step, history valid,
qdd[2], p_s, previous p_s, chamber peaks over the call[4], time above the seal
limit over the call[4].  ``tvc_terms`` fills 45 doubles: M[2x2], bias[2], J_l[2x2], lengths[2],
F_T_S[3x3], J_w[3x2], J_w_dot q_dot[3], w[3], C3 in F[2x3], axes[2x3] (row-major);
``tvc_outputs`` fills 71 (``tvc_layout(2)``): those, then speeds[2], forces[2], friction[2],
p_A[2], p_B[2], at_end_stop[2], qdd[2], omega_dot[3], base moment z (joint,
total), kinetic and potential energy, spare, the orientation quaternion (x, y,
z, w; w >= 0).  ``tvc_advance_outputs`` is ``tvc_advance`` followed by
``tvc_outputs`` at the last spool angles: one control period in one call, so
the per-period cost is one crossing of the ctypes boundary.

``tvc_sensor_frame(P, S, in, noise, out)`` is the DAQ frame of
:class:`tvc_sim.sensors.SensorModel` (one call per frame).  Its parameter
array (``tvc_sensor_layout(0)`` doubles): IMU heights[2], gravity[3], DLPF on,
frame period, the accelerometer filter's read row[4] and full rows[2x4], the
gyroscope's the same, then per channel of the frame (21): lsb, offset,
count_min, count_max, si_min, si_max, bias (seven blocks of 21), the noise
sigmas[14] and the channel of each standard normal[14].  State
(``tvc_sensor_layout(1)``): the 12 filters' x[12x2], their last inputs[12],
started.  ``in`` (24): F_T_S[3x3], omega[3], omega_dot[3], alpha, beta,
p_A[2], p_B[2], p_s, forces[2]; ``noise``: the 14 standard normals;
``out`` (42): the codes, then their SI values.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import subprocess
import tempfile
import threading
from pathlib import Path

SOURCE = Path(__file__).with_name('_plant_step.c')
_LOCK = threading.Lock()
_LIB: ctypes.CDLL | None = None
_TRIED = False
_DOUBLES = ctypes.c_void_p     # callers pass arr.ctypes.data of C-contiguous float64 arrays


def _cache_dir() -> Path:
    base = os.environ.get('XDG_CACHE_HOME') or os.path.join(os.path.expanduser('~'), '.cache')
    for d in (Path(base) / 'tvc_sim', Path(tempfile.gettempdir()) / f'tvc_sim-{os.getuid()}'):
        try:
            d.mkdir(parents=True, exist_ok=True)
            if os.access(d, os.W_OK):
                return d
        except OSError:
            continue
    raise OSError('no writable cache directory for the compiled plant step')


def compile_cached(sources, stem: str, flags=(), suffix: str = '.so', depends=(), libs=()) -> Path:
    """Compile C ``sources`` with the system compiler into the cache, once per content.

    The output ``<stem>_<hash><suffix>`` is keyed by the contents of
    ``sources`` and ``depends`` (headers) and by the compiler and ``flags``,
    so a changed file or flag builds anew and concurrent processes never see
    a half-written file (built under a temporary name, then renamed).

    Parameters
    ----------
    sources : sequence of path-like
        C files to compile and link.
    stem : str
        Name of the output, without hash and suffix.
    flags : sequence of str
        Compiler and linker flags (``-O2 -shared -fPIC`` for a library).
    suffix : str
        ``.so`` for a shared library, ``''`` for an executable.
    depends : sequence of path-like
        Further files whose content the output depends on.
    libs : sequence of str
        Libraries to link, after the sources (``-lm``).

    Returns
    -------
    Path
        The compiled file.

    Raises
    ------
    OSError, subprocess.SubprocessError
        No compiler, a compilation error (its stderr in the message) or no writable cache.
    """
    cc = os.environ.get('CC', 'cc')
    h = hashlib.sha256(' '.join([cc, *flags, *libs]).encode())
    for f in [*sources, *depends]:
        h.update(Path(f).read_bytes())
    target = _cache_dir() / f'{stem}_{h.hexdigest()[:16]}{suffix}'
    if not target.exists():
        tmp = target.with_name(f'{target.name}.{os.getpid()}.tmp')
        proc = subprocess.run([cc, *flags, '-o', str(tmp), *map(str, sources), *libs],
                              capture_output=True, text=True, timeout=120)
        if proc.returncode != 0:
            raise subprocess.SubprocessError(f'{cc} failed on {stem}: {proc.stderr[-2000:]}')
        os.replace(tmp, target)
    return target


def _build() -> ctypes.CDLL:
    target = compile_cached([SOURCE], '_plant_step', ['-O3', '-fno-math-errno', '-shared', '-fPIC'], libs=['-lm'])
    lib = ctypes.CDLL(str(target))
    lib.tvc_layout.argtypes = [ctypes.c_int]
    lib.tvc_layout.restype = ctypes.c_int
    lib.tvc_advance.argtypes = [_DOUBLES, _DOUBLES, ctypes.c_int, _DOUBLES, _DOUBLES, _DOUBLES]
    lib.tvc_advance.restype = None
    lib.tvc_terms.argtypes = [_DOUBLES, _DOUBLES, _DOUBLES, _DOUBLES]
    lib.tvc_terms.restype = None
    lib.tvc_outputs.argtypes = [_DOUBLES, _DOUBLES, _DOUBLES, _DOUBLES]
    lib.tvc_outputs.restype = None
    lib.tvc_advance_outputs.argtypes = [_DOUBLES, _DOUBLES, ctypes.c_int, _DOUBLES, _DOUBLES, _DOUBLES,
                                        _DOUBLES]
    lib.tvc_advance_outputs.restype = None
    lib.tvc_sensor_layout.argtypes = [ctypes.c_int]
    lib.tvc_sensor_layout.restype = ctypes.c_int
    lib.tvc_sensor_frame.argtypes = [_DOUBLES] * 5
    lib.tvc_sensor_frame.restype = None
    return lib


def load() -> ctypes.CDLL | None:
    """The compiled step library, or None when it cannot be built here."""
    global _LIB, _TRIED
    with _LOCK:
        if not _TRIED:
            _TRIED = True
            try:
                _LIB = _build()
            except (OSError, subprocess.SubprocessError):
                _LIB = None
        return _LIB
