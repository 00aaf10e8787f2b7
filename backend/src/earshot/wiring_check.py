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
from earshot.audio.bundle_writer import MicPair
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


def wiring_evidence(
    rate_hz: float, mics_m: MicPair, speed_of_sound_m_s: float, params: Parameters
) -> WiringEvidence:
    """An empty gathering of a recording's wiring evidence, for a pair at that rate."""
    layout = FrameLayout.for_rate(
        rate_hz, params.model_copy(update={"band_low_hz": WIRING_BAND_LOW_HZ})
    )
    return WiringEvidence(layout, PairGeometry.from_mics(mics_m, rate_hz, speed_of_sound_m_s))


def channel_line(recording: str, robot: str, evidence: WiringEvidence) -> str | None:
    """The line for a recording with a channel silent or far below the other, if it has one."""
    difference_db = evidence.level_difference_db()
    if difference_db is None or abs(difference_db) <= CHANNEL_LEVEL_DIFFERENCE_MAX_DB:
        return None
    quiet, loud = (1, 0) if difference_db < 0 else (0, 1)
    how = (
        "silent"
        if math.isinf(difference_db)
        else f"{abs(difference_db):.0f} dB below channel {loud}"
    )
    return (
        f"{recording}: channel {quiet} (microphone {quiet} of {robot}) is {how}"
        " in the band: is the microphone dead, unplugged or turned down?"
    )


def polarity_line(robot: str, leans: list[float]) -> str | None:
    """The line for a robot whose recordings' median lean says a microphone is inverted."""
    median_lean = statistics.median(leans) if leans else None
    if median_lean is None or median_lean >= POLARITY_LEAN_MAX:
        return None
    return (
        f"{robot}: below c/4d its microphones hear sound in opposite phase (median"
        f" lean {median_lean:+.2f} over {len(leans)} recording(s), where a"
        " pair wired right leans positive): one microphone is likely wired with"
        " inverted polarity, and every bearing it gives is wrong"
    )


def _robot_lines(
    robot: RobotRecordings, speed_of_sound_m_s: float, params: Parameters
) -> list[str]:
    lines: list[str] = []
    leans: list[float] = []
    for recording in robot.recordings:
        evidence = wiring_evidence(
            recording.sample_rate_hz, robot.mics_m, speed_of_sound_m_s, params
        )
        for block in recording.blocks(evidence.layout.window_frames * WINDOWS_PER_READ):
            evidence.add(block.samples)
        line = channel_line(recording.name, robot.id, evidence)
        if line is not None:
            lines.append(line)
        polarity = evidence.polarity_lean()
        if polarity is not None:
            leans.append(polarity.lean)
    line = polarity_line(robot.id, leans)
    return lines if line is None else [*lines, line]
