"""What makes an identification less than it looks: its warnings, each a code and a message.

``fosusp identify`` prints each on stderr and writes them to ``results.json`` under
``fit_warnings`` as ``{"code", "message"}`` (decide on the code): the model missing the
records (``model_does_not_fit``), estimates that test nothing (``band_beyond_excitation``,
``low_coherence``, ``residual_large``), intervals the bootstrap does not confirm
(``intervals_disagree``, ``bootstrap_thin``), a sprung mass far from the design's
(``ms_not_the_design``) and an older bag whose network is taken from its port
(``network_not_recorded``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from fosusp_core.contract import PORT_TOPIC

if TYPE_CHECKING:
    from fosusp_core.identify import Identification

__all__ = ["MS_RATIO_BOUNDS", "PORT_NOISE_PCT", "fit_warnings", "mass_warnings", "network_warnings"]


def fit_warnings(result: Identification, *, band_limit: float | None = None) -> list[dict[str, str]]:
    """What makes the result less than it looks, as ``{"code", "message"}``: the model missing the
    records, a band beyond the run's excitation (``band_limit`` [Hz], its spec's low-pass), estimates
    too noisy to test it by, intervals that disagree or that a fit at design belies, a bootstrap too
    thin to check them. Empty for a sound fit."""
    from fosusp_core.identify import BOOT_RATIO_BOUNDS, MIN_SEGMENTS

    what = "|Z|" if result.model.mechanics else "|Y|"
    out = _model_warnings(result, what) + _excitation_warnings(result, what, band_limit)
    if result.disagreeing:
        lo, hi = BOOT_RATIO_BOUNDS
        names = ", ".join(f"{n} (boot {result[n].boot_ratio:.2f})" for n in result.disagreeing)
        out.append(
            {
                "code": "intervals_disagree",
                "message": f"intervals disagree: not trustworthy: {names}: the bootstrap's spread is outside "
                f"{lo:g}..{hi:g} times the Jacobian's (a direction the records barely act on); "
                "counted as not determined",
            }
        )
    if not result.bootstrap_checked and result.free:
        n = result.segments
        held = "no bootstrap" if n < 2 else f"the bootstrap rests on {n} segments"
        out.append(
            {
                "code": "bootstrap_thin",
                "message": f"{held} (fewer than {MIN_SEGMENTS} of 10 s): the boot column does not check the intervals; "
                "record longer (or more runs) for a check",
            }
        )
    return out


PORT_NOISE_PCT = 0.01
"""A port fit that misses estimates more accurate than this [% of |Y|, median] is said to follow
the most accurate of them: no measurement is that fine, a noise-free (simulated) port is."""


def _model_warnings(result: Identification, what: str) -> list[dict[str, str]]:
    from fosusp_core.identify import CHI2_LIMIT

    if result.model_fits:
        return []
    if result.model.mechanics:
        check = (
            "check the masses (--ms, the suspension's), --band, the --fix values (b is the inertance [kg]) "
            "and --topology"
        )
    else:
        check = "check --band, the --fix values and --topology against the network built"
        noise = 100.0 * float(np.median(result.frf.std / np.abs(result.frf.H)))
        if noise < PORT_NOISE_PCT:
            # Found on the simulated bench's built network with its port read exactly: the
            # estimates sit on its realisation within their noise, 0.3 % off the ideal elements.
            check += (
                f"; the port's estimates have a noise of a median {noise:.2g} % of |Y| (a port measured without "
                "noise, as on a simulated bench whose sensors.port_voltage_noise and port_current_noise are 0): "
                "a network built from approximations (a fractional element as "
                "a chain of cells, tenths of a percent off its ideal) misses a model of ideal elements by thousands "
                "of times that, so the fit follows the most accurate estimates and gives way elsewhere (see the "
                "--report Bode plot): its values are a compromise, not the network's"
            )
    return [
        {
            "code": "model_does_not_fit",
            "message": f"the model does not describe the records: reduced chi-square {result.chi2_red:.3g} "
            f"(> {CHI2_LIMIT:g}), residual {result.residual_rms_pct:.3g} % RMS of {what}; the intervals assume it "
            f"does and mean nothing here: {check}",
        }
    ]


def _excitation_warnings(result: Identification, what: str, band_limit: float | None) -> list[dict[str, str]]:
    """Estimates that test nothing: a band above the run's low-pass, too noisy on the whole, or
    octaves of low coherence. Chi-square cannot see these: the estimates' noise is honest there."""
    from fosusp_core.identify import COHERENCE_FLOOR, RESIDUAL_LIMIT_PCT

    out = []
    hi = float(result.frf.f.max())
    if band_limit is not None and hi > band_limit:
        out.append(
            {
                "code": "band_beyond_excitation",
                "message": f"--band reaches {hi:.3g} Hz, above the run's band limit of {band_limit:g} Hz (its spec "
                f"plays the road low-passed there): the estimates above it are of little excitation; "
                f"--band {result.frf.f.min():.2g},{band_limit:g} keeps to what the run excites",
            }
        )
    if result.low_coherence:
        octaves = ", ".join(f"{a:.3g}-{b:.3g} Hz ({m:.2f})" for a, b, m in result.low_coherence)
        out.append(
            {
                "code": "low_coherence",
                "message": f"low coherence (median below {COHERENCE_FLOOR:g}) in {octaves}: the estimates there are "
                "mostly noise, too little excitation; narrow --band to where the run excites the strut",
            }
        )
    if result.residual_large and result.model_fits:  # else the model misses: said by model_does_not_fit
        out.append(
            {
                "code": "residual_large",
                "message": f"residual {result.residual_rms_pct:.3g} % RMS of {what} (> {RESIDUAL_LIMIT_PCT:g} %): "
                f"the estimates are too noisy to test the model by (reduced chi-square {result.chi2_red:.3g} says "
                "only that the noise is as large as estimated): narrow --band to the excitation or record longer",
            }
        )
    return out


MS_RATIO_BOUNDS = (0.8, 1.25)
"""A ``--ms`` outside these times the suspension's sprung mass is warned of (see :func:`mass_warnings`)."""


def mass_warnings(result: Identification, ms: float, design: float) -> list[dict[str, str]]:
    """The strut force is ``-ms a``: a wrong ``ms`` scales k, c, b and the network alike and the
    fit still looks good (the records cannot tell), so a mass far from the design's is said."""
    lo, hi = MS_RATIO_BOUNDS
    if not result.model.mechanics or lo <= ms / design <= hi:
        return []
    return [
        {
            "code": "ms_not_the_design",
            "message": f"--ms {ms:g} kg is {ms / design:.3g} x the suspension's sprung mass ({design:g} kg): the strut "
            "force is ms times the body's acceleration, so k, c, b and the network come out scaled by the same factor "
            "and the fit cannot show it; give the mass weighed on the rig",
        }
    ]


def network_warnings(facts: dict[str, Any]) -> list[dict[str, str]]:
    """An older bag's network taken from whether its port was measured: said, it may be wrong."""
    unsaid = facts.get("network_not_recorded") or []
    if not unsaid:
        return []
    how = facts["network_on_the_rig"]
    one = len(unsaid) == 1
    holds = ("it holds" if one else "they hold") if how == "built" else ("it has no" if one else "they have no")
    return [
        {
            "code": "network_not_recorded",
            "message": f"{', '.join(unsaid)}: the record does not say whether the network was built on the motor or "
            f"emulated (recorded before the run summaries said so): taken as {how}, as {holds} {PORT_TOPIC}",
        }
    ]
