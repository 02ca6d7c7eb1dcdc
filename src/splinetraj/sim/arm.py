"""Arm models for the closed-loop check: the shipped MJCF files and their conventions.

Shipped models (``splinetraj/sim/models/*.xml``):

* ``'planar2'``: an illustrative planar 2-link arm in a vertical plane.
* ``'planar2_compliant'``: the same arm with a spring-damper between each motor and
  its link (an extra joint per axis); first resonances near 5.6 and 7.4 Hz.
* ``'panda'``: a 7-joint arm with the published figures of the Franka Emika Panda
  (torque limits 87/87/87/87/12/12/12 Nm; masses and inertias identified by Gaz et
  al., 2019). The XML files state their sources and approximations.

Conventions (so that your own MJCF works too): one ``<motor>`` actuator per axis,
in axis order, its ``ctrlrange`` being the torque limit; the actuated joint is the
motor side; a joint named ``<motor joint>_spring`` makes the axis compliant (link
angle = motor + spring); keyframe ``'home'`` is the rest pose of undriven axes.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..exceptions import InputError
from ..segments import readonly

__all__ = ["ArmModel", "load_model", "MODEL_NAMES"]

#: Names of the shipped models.
MODEL_NAMES = ("planar2", "planar2_compliant", "panda")

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]


@dataclass(frozen=True, eq=False)
class ArmModel:
    """A MuJoCo model with the bookkeeping the simulator needs.

    Attributes
    ----------
    name : str
    model : mujoco.MjModel
    axis_names : tuple of str
        One per actuator (motor joint names).
    motor_qpos, motor_dof : (n_axes,) int arrays
        Addresses of the motor-side joints in ``qpos`` / ``qvel``.
    spring_qpos, spring_dof : (n_axes,) int arrays or None
        Addresses of the deflection joints (compliant models), else None.
    stiffness : (n_axes,) array or None
        Transmission stiffness, Nm/rad (compliant models).
    torque_limit : (n_axes,) array
        Symmetric motor torque limit, Nm.
    home : (n_axes,) array
        Link-side rest pose, rad.
    position_range : (n_axes, 2) array
        Recorded joint ranges, rad (not enforced by the simulation).
    max_velocity, max_torque_rate : (n_axes,) arrays or None
        Published limits when the MJCF gives them (custom numerics
        ``splinetraj_max_velocity``, ``splinetraj_max_torque_rate``).
    source : str
        Where the figures come from (custom text ``splinetraj_source``).
    """

    name: str
    model: Any
    axis_names: tuple[str, ...]
    motor_qpos: IntArray
    motor_dof: IntArray
    spring_qpos: IntArray | None
    spring_dof: IntArray | None
    stiffness: FloatArray | None
    torque_limit: FloatArray
    home: FloatArray
    position_range: FloatArray
    max_velocity: FloatArray | None
    max_torque_rate: FloatArray | None
    source: str

    @property
    def n_axes(self) -> int:
        return len(self.axis_names)

    @property
    def compliant(self) -> bool:
        return self.spring_qpos is not None

    def __repr__(self) -> str:
        kind = "compliant" if self.compliant else "rigid"
        return f"ArmModel({self.name!r}, n_axes={self.n_axes}, {kind})"

    def motor_inertia_diagonal(self) -> FloatArray:
        """Diagonal of the joint-space inertia on the motor joints at the home pose,
        kg m^2 (includes rotor inertia and everything the joint carries)."""
        import mujoco

        d = mujoco.MjData(self.model)
        d.qpos[self.motor_qpos] = self.home
        mujoco.mj_forward(self.model, d)
        full = np.zeros((self.model.nv, self.model.nv))
        mujoco.mj_fullM(self.model, d, full)
        return np.diag(full)[self.motor_dof].copy()

    def scaled_copy(self, mass_scale: float) -> Any:
        """A copy of the MjModel with link masses and inertias times `mass_scale`."""
        import copy

        m = copy.deepcopy(self.model)
        m.body_mass[:] *= mass_scale
        m.body_inertia[:] *= mass_scale
        return m


def _model_path(name: str | Path) -> Path:
    if isinstance(name, str) and name in MODEL_NAMES:
        return Path(str(resources.files("splinetraj.sim") / "models" / f"{name}.xml"))
    path = Path(name)
    if path.suffix.lower() != ".xml" or not path.is_file():
        raise InputError(
            f"`model` must be one of {', '.join(map(repr, MODEL_NAMES))} or a path to an "
            f"MJCF .xml file; got {str(name)!r}"
        )
    return path


def load_model(name: str | Path = "planar2") -> ArmModel:
    """Load a shipped arm model (by name) or an MJCF file following the conventions.

    Parameters
    ----------
    name : str or path
        ``'planar2'``, ``'planar2_compliant'``, ``'panda'``, or a path to an MJCF file.

    Returns
    -------
    ArmModel

    Raises
    ------
    InputError
        An unknown name, a missing file, or an MJCF that breaks the conventions (no
        motor actuators, an actuator not on a hinge joint, an unlimited control
        range).

    Examples
    --------
    >>> arm = load_model("panda")
    >>> arm, arm.torque_limit.tolist()
    (ArmModel('panda', n_axes=7, rigid), [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0])
    """
    import mujoco

    path = _model_path(name)
    try:
        m = mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:
        raise InputError(f"`model` file {str(path)!r} does not load: {exc}") from None
    if m.nu == 0:
        raise InputError(f"`model` {str(path)!r} has no actuators (one <motor> per axis)")
    axis_names, mq, md, sq, sd, k = [], [], [], [], [], []
    for a in range(m.nu):
        if m.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_JOINT:
            raise InputError(f"`model` actuator {a} must act on a joint")
        j = int(m.actuator_trnid[a, 0])
        if m.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
            raise InputError(f"`model` actuator {a} must act on a hinge joint")
        if not m.actuator_ctrllimited[a]:
            raise InputError(f"`model` actuator {a} needs a ctrlrange (the torque limit)")
        jname = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j)
        axis_names.append(jname)
        mq.append(m.jnt_qposadr[j])
        md.append(m.jnt_dofadr[j])
        sj = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{jname}_spring")
        if sj >= 0:
            sq.append(m.jnt_qposadr[sj])
            sd.append(m.jnt_dofadr[sj])
            k.append(m.jnt_stiffness[sj])
    compliant = bool(sq)
    if compliant and len(sq) != m.nu:
        raise InputError(f"`model` {str(path)!r}: either every axis has a _spring joint or none")
    limit = np.abs(m.actuator_ctrlrange).min(axis=1)
    key = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home")
    home = np.zeros(m.nu)
    if key >= 0:
        qk = m.key_qpos[key]
        home = qk[np.array(mq)] + (qk[np.array(sq)] if compliant else 0.0)
    jid = m.actuator_trnid[:, 0]

    def numeric(field: str) -> FloatArray | None:
        i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_NUMERIC, field)
        if i < 0:
            return None
        adr, size = m.numeric_adr[i], m.numeric_size[i]
        return readonly(np.array(m.numeric_data[adr : adr + size], dtype=np.float64))

    t = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TEXT, "splinetraj_source")
    source = ""
    if t >= 0:
        adr, size = m.text_adr[t], m.text_size[t]
        source = bytes(m.text_data[adr : adr + size - 1]).decode()
    ints = lambda v: readonly(np.array(v, dtype=np.intp))  # noqa: E731
    return ArmModel(
        name=str(name) if isinstance(name, str) and name in MODEL_NAMES else path.stem,
        model=m,
        axis_names=tuple(axis_names),
        motor_qpos=ints(mq),
        motor_dof=ints(md),
        spring_qpos=ints(sq) if compliant else None,
        spring_dof=ints(sd) if compliant else None,
        stiffness=readonly(np.array(k, dtype=np.float64)) if compliant else None,
        torque_limit=readonly(limit.astype(np.float64)),
        home=readonly(np.asarray(home, dtype=np.float64)),
        position_range=readonly(np.array(m.jnt_range[jid], dtype=np.float64)),
        max_velocity=numeric("splinetraj_max_velocity"),
        max_torque_rate=numeric("splinetraj_max_torque_rate"),
        source=source,
    )
