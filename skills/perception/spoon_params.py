"""detect_spoon_in_bowl's tuning, one frozen dataclass with units in the field names."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class SpoonParams:
    """detect_spoon_in_bowl's tuning (``skill_params: {detect_spoon_in_bowl: {...}}``)."""

    cell_m: float = 0.0025   # m, top-down height image resolution
    max_rim_m: float = 0.15   # m, the tallest bowl rim (the height image's range)
    full_coverage: float = 0.6   # a rim in full view: at least this fraction of it seen
    partial_coverage: float = 0.3   # a partly visible rim: at least this fraction of it
    split_colour: float = 0.06   # colour-feature distance that tells two objects apart
    rim_top_m: float = 0.004   # m, the rim's top: points this close below its height
    rim_max_shift_m: float = 0.03   # m, the refined rim circle is this close to the Hough one
    rim_rms_m: float = 0.003   # m, the refined rim circle's RMS residual
    bin_m: float = 0.008   # m, bins along a rod candidate's axis of its width profile
    tube_m: float = 0.03   # m, the width profile looks this far from the axis
    narrow: float = 1.5   # a handle bin is at most this x the rod's diameter (+ 2 mm) wide
    trim_m: float = 0.004   # m, the handle run's ends left out of the axis refit
    rod_colour: float = 0.1   # chromaticity distance of the rod's points from its median
    end_gap_m: float = 0.006   # m, a gap along the axis this long ends the rod
    handle_run: float = 0.75   # a rod's narrow run is at least this x the shortest rod
    over_rim: float = 1.05   # the handle run reaches this x the rim radius from the centre
    rod_length_m: tuple[float, float] = (0.06, 0.30)   # the spoon's plausible lengths
    max_radius_m: float = 0.015                        # its thickest rod radius
    seed: int = 0                                      # RANSAC's draws


DEFAULTS = SpoonParams()
