"""The wiring check of a bundle: what its recordings say is wrong with a robot's pair.

A replay of a mission recorded with a microphone inverted or dead gives a map that is
wrong everywhere and says nothing of why; the team's engineer setting up a robot, or a
researcher given its recordings, is told instead (`earshot replay` and `earshot
bearings` print these lines on stderr, beside the audio they skip).
"""

from __future__ import annotations

import math
import statistics

from earshot.audio.bundle import Bundle, RobotRecordings
from earshot.bearings import WINDOWS_PER_READ
from earshot.dsp.geometry import PairGeometry
from earshot.dsp.spectra import FrameLayout
from earshot.dsp.wiring import (
    CHANNEL_LEVEL_DIFFERENCE_MAX_DB,
    POLARITY_LEAN_MAX,
    WIRING_BAND_LOW_HZ,
    WiringEvidence,
)
from earshot.params import Parameters


def wiring_lines(bundle: Bundle, params: Parameters) -> list[str]:
    """One human line per robot whose pair looks inverted, and per recording with a dead channel."""
    lines: list[str] = []
    for robot in bundle.robots:
        lines += _robot_lines(robot, bundle.speed_of_sound_m_s, params)
    return lines


def _robot_lines(
    robot: RobotRecordings, speed_of_sound_m_s: float, params: Parameters
) -> list[str]:
    lines: list[str] = []
    leans: list[float] = []
    for recording in robot.recordings:
        rate = recording.sample_rate_hz
        layout = FrameLayout.for_rate(
            rate, params.model_copy(update={"band_low_hz": WIRING_BAND_LOW_HZ})
        )
        pair = PairGeometry.from_mics(robot.mics_m, rate, speed_of_sound_m_s)
        evidence = WiringEvidence(layout, pair)
        for block in recording.blocks(layout.window_frames * WINDOWS_PER_READ):
            evidence.add(block.samples)
        difference_db = evidence.level_difference_db()
        if difference_db is not None and abs(difference_db) > CHANNEL_LEVEL_DIFFERENCE_MAX_DB:
            quiet, loud = (1, 0) if difference_db < 0 else (0, 1)
            how = (
                "silent"
                if math.isinf(difference_db)
                else f"{abs(difference_db):.0f} dB below channel {loud}"
            )
            lines.append(
                f"{recording.name}: channel {quiet} (microphone {quiet} of {robot.id}) is {how}"
                " in the band: is the microphone dead, unplugged or turned down?"
            )
        polarity = evidence.polarity_lean()
        if polarity is not None:
            leans.append(polarity.lean)
    median_lean = statistics.median(leans) if leans else None
    if median_lean is not None and median_lean < POLARITY_LEAN_MAX:
        lines.append(
            f"{robot.id}: below c/4d its microphones hear sound in opposite phase (median"
            f" lean {median_lean:+.2f} over {len(leans)} recording(s), where a"
            " pair wired right leans positive): one microphone is likely wired with"
            " inverted polarity, and every bearing it gives is wrong"
        )
    return lines
