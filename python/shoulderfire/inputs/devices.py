"""Muzzle devices: named presets of a device's action on the gas jet (docs/devices.md).

A device acts on the part of each shot's pulse after muzzle exit, the gas jet (MODEL.md,
"Muzzle devices"): the weapon receives (1 - eta) of the jet's force along the bore, and
the ports throw the fractions ``kappa_v`` (up) and ``kappa_h`` (to the shooter's right)
of it sideways, which push the muzzle down and to the left.

The published numbers for real devices are mostly vendor claims (a brake's "recoil
reduction" in percent) or secondary sources; none is a measurement of this model's
fractions. Each preset says where its values come from and how firm they are, the way
the cartridge presets do. Use them as starting points, and calibrate or optimise the
fractions for a real design.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict

from ..util.errors import InputError
from ..util.validation import did_you_mean


@dataclass(frozen=True)
class Device:
    """A muzzle device's action on the gas jet.

    Attributes
    ----------
    eta : float
        Axial efficiency (1): the weapon receives (1 - eta) of the jet's axial force.
        0 is a bare muzzle; 0 <= eta <= 2.
    kappa_v : float
        Vertical port fraction (1), in [-1, 1]: gas thrown up (> 0) pushes the muzzle down.
    kappa_h : float
        Lateral port fraction (1), in [-1, 1]: gas thrown to the shooter's right (> 0)
        pushes the muzzle left.
    description : str
        What it is.
    source : str
        Where the values come from, and how firm they are.
    """

    eta: float
    kappa_v: float
    kappa_h: float
    description: str
    source: str

    def fields(self) -> Dict[str, float]:
        """The burst fields it sets: eta, kappa_v, kappa_h."""
        return {"eta": self.eta, "kappa_v": self.kappa_v, "kappa_h": self.kappa_h}


#: The presets, by name.
DEVICES: Dict[str, Device] = {
    "bare": Device(0.0, 0.0, 0.0, "a bare muzzle: the jet acts along the bore", "definition"),
    "flash-hider": Device(
        0.05, 0.0, 0.0, "a closed-tine or prong flash hider: it scarcely redirects the jet",
        "assumption: flash hiders are designed to cool, not to turn, the gas; a few percent of axial "
        "effect is the order of magnitude secondary sources quote (secondary)"),
    "a2-birdcage": Device(
        0.10, 0.02, 0.0, "the A2 'birdcage' of the M16A2/M4: ports on top only, closed bottom",
        "secondary: the closed bottom was added to reduce muzzle rise and dust; recoil reduction is usually "
        "put at ~10 %; the vertical fraction is an assumption sized to its top slots"),
    "two-port-brake": Device(
        0.30, 0.0, 0.0, "a two-port (side-venting) muzzle brake",
        "vendor claims of 30-40 % recoil reduction for two-port brakes, here applied to the jet only "
        "(vendor claim)"),
    "three-port-brake": Device(
        0.45, 0.01, 0.0, "a three-port brake with a slight upward bias",
        "vendor claims of 40-60 % recoil reduction for three-port brakes (vendor claim); the upward bias "
        "is an assumption"),
}


def device(name: str) -> Device:
    """The preset ``name`` of :data:`DEVICES`."""
    try:
        return DEVICES[name]
    except (KeyError, TypeError):
        raise InputError(f"unknown muzzle device {name!r}{did_you_mean(str(name), tuple(DEVICES))}; "
                         f"presets are {sorted(DEVICES)}") from None
