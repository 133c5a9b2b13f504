"""The mixer, offline: blocks mixed into numpy buffers, checked against the mix computed
independently as a sum of scaled, panned sources over the frames each voice plays, clipped."""

from __future__ import annotations

import math

import numpy as np
import pytest
from audio_inputs import RATE, known_sound
from campaign import cases, seed
from sinewy.audio.mixer import BLOCK, Mixer, VoiceState, pan_gains
from sinewy.audio.sound import Sound

SQRT2 = math.sqrt(2.0)
TOLERANCE = 2e-6  # float32 products and sums against float64


def reference(total: int, pieces: list[tuple], master: np.ndarray | float = 1.0) -> np.ndarray:
    """The mix of ``pieces`` (sound, first frame, end frame, sample offset, gain, (left,
    right), loop) over ``total`` frames: each piece adds gain * pan * its samples from
    ``offset`` on; the sum times ``master`` (per frame) is clipped to [-1, 1]."""
    out = np.zeros((total, 2))
    for sound, start, end, offset, gain, (left, right), loop in pieces:
        index = offset + np.arange(end - start)
        if loop:
            index %= sound.frames
        out[start:end] += gain * sound.samples[index].astype(np.float64) * [left, right]
    return np.clip(out * np.reshape(master, (-1, 1)), -1.0, 1.0)


def mix_blocks(mixer: Mixer, sizes: list[int], events: dict[int, object]) -> np.ndarray:
    """Mix blocks of ``sizes`` one after the other, calling ``events[k](frame)`` first when
    block ``k`` starts at ``frame``; returns the frames end to end."""
    blocks, frame = [], 0
    for k, size in enumerate(sizes):
        if k in events:
            events[k](frame)
        out = np.full((size, 2), np.nan, np.float32)  # every frame must be written
        mixer.mix(out)
        blocks.append(out)
        frame += size
    return np.concatenate(blocks)


def test_pan_law_is_constant_power_with_unity_at_the_centre() -> None:
    # values of cos and sin at multiples of pi/8, from their closed forms
    cos_3pi8 = math.sqrt(2 - SQRT2) / 2
    sin_3pi8 = math.sqrt(2 + SQRT2) / 2
    expected = {-1.0: (SQRT2, 0.0), 0.0: (1.0, 1.0), 1.0: (0.0, SQRT2),
                0.5: (SQRT2 * cos_3pi8, SQRT2 * sin_3pi8),
                -0.5: (SQRT2 * sin_3pi8, SQRT2 * cos_3pi8)}
    for pan, (left, right) in expected.items():
        assert pan_gains(pan) == pytest.approx((left, right), abs=1e-12), pan
    pans = np.linspace(-1, 1, 201)
    gains = np.array([pan_gains(p) for p in pans])
    np.testing.assert_allclose((gains**2).sum(axis=1), 2.0, atol=1e-12)  # constant power
    assert (np.diff(gains[:, 0]) < 0).all() and (np.diff(gains[:, 1]) > 0).all()


def test_a_scripted_session_over_blocks_is_the_sum_of_its_voices() -> None:
    """Voices start, end mid-block, are stopped, stolen (polyphony 2) and re-panned; music
    loops across blocks and within one; blocks of odd sizes, one longer than ``BLOCK``."""
    a = known_sound(1, 700, polyphony=2, volume=0.8)
    b = known_sound(2, 120)
    music = known_sound(3, 333)
    mixer = Mixer(RATE)
    v: dict[str, object] = {}
    sizes = [300, 1, 517, BLOCK + 700, 64, 999, 100, 400]
    starts = np.cumsum([0, *sizes])

    def k0(frame: int) -> None:
        v["a1"] = mixer.play(a, 0.5, -1.0)
        v["b1"] = mixer.play(b, 1.0, 0.5)
        v["m"] = mixer.play_music(music, volume=0.7)

    def k2(frame: int) -> None:
        v["a3"] = mixer.play(a, 1.0, 1.0)  # a has 2 voices: a1, the oldest, is stolen

    def k3(frame: int) -> None:
        mixer.stop(v["a2"])
        v["b2"] = mixer.play(b, 0.25, -0.5)
        v["a3"].pan = -0.25

    def k4(frame: int) -> None:
        mixer.master = 0.5

    def k6(frame: int) -> None:
        v["b3"] = mixer.play(b, 1.0, 0.0)
        v["b4"] = mixer.play(b, 2.0, 0.1)
        mixer.stop_music()

    def k7(frame: int) -> None:
        mixer.stop(b)  # every voice of b, at once

    events = {0: k0, 1: lambda f: v.setdefault("a2", mixer.play(a, 1.0, 0.0)), 2: k2, 3: k3,
              4: k4, 6: k6, 7: k7}
    got = mix_blocks(mixer, sizes, events)

    s = starts
    pieces = [
        (a, 0, s[2], 0, 0.8 * 0.5, pan_gains(-1.0), False),              # a1, stolen at k2
        (b, 0, 120, 0, 1.0, pan_gains(0.5), False),                       # b1, to its end
        (music, 0, s[6], 0, 0.7, (1.0, 1.0), True),                       # the loop
        (a, s[1], s[3], 0, 0.8, (1.0, 1.0), False),                       # a2, stopped at k3
        (a, s[2], s[3], 0, 0.8, pan_gains(1.0), False),                   # a3, then re-panned
        (a, s[3], s[2] + 700, s[3] - s[2], 0.8, pan_gains(-0.25), False),
        (b, s[3], s[3] + 120, 0, 0.25, pan_gains(-0.5), False),           # b2
        (b, s[6], s[7], 0, 1.0, (1.0, 1.0), False),                       # b3, b4: stopped
        (b, s[6], s[7], 0, 2.0, pan_gains(0.1), False),
    ]
    master = np.where(np.arange(len(got)) >= s[4], 0.5, 1.0)
    np.testing.assert_allclose(got, reference(len(got), pieces, master), atol=TOLERANCE)
    states = {name: voice.state for name, voice in v.items()}
    assert states == {"a1": VoiceState.STOLEN, "b1": VoiceState.FINISHED,
                      "m": VoiceState.STOPPED, "a2": VoiceState.STOPPED,
                      "a3": VoiceState.FINISHED, "b2": VoiceState.FINISHED,
                      "b3": VoiceState.STOPPED, "b4": VoiceState.STOPPED}
    assert v["a3"].position == 700 and mixer.voices() == [] and mixer.music is None


def test_the_music_loop_is_seamless_also_when_it_is_shorter_than_a_block() -> None:
    for frames, sizes in ((37, [100, 5, 256, 3000]), (1000, [999, 1, 1, 998, 1001])):
        music = known_sound(7, frames)
        mixer = Mixer(RATE)
        mixer.play_music(music)
        got = mix_blocks(mixer, sizes, {})
        expected = np.tile(music.samples, (len(got) // frames + 1, 1))[:len(got)]
        np.testing.assert_array_equal(got, expected)  # gain 1, centre: the samples as they are


def test_music_without_loop_ends_and_a_new_track_replaces_the_old() -> None:
    first, second = known_sound(8, 150), known_sound(9, 90)
    mixer = Mixer(RATE)
    one = mixer.play_music(first, loop=False)
    got = mix_blocks(mixer, [100, 100], {})
    assert one.state is VoiceState.FINISHED and mixer.music is None
    np.testing.assert_array_equal(got[:150], first.samples)
    assert not got[150:].any()
    one = mixer.play_music(first)
    two = mixer.play_music(second)
    assert one.state is VoiceState.STOPPED and mixer.music is two
    np.testing.assert_array_equal(mix_blocks(mixer, [90], {}), second.samples)


def test_the_sum_is_clipped_at_full_scale_after_the_master_volume() -> None:
    loud = Sound(np.full((64, 2), 0.7, np.float32), RATE, name="loud")
    low = Sound(np.full((64, 2), -0.7, np.float32), RATE, name="low")
    mixer = Mixer(RATE)
    for _ in range(2):
        mixer.play(loud)
        mixer.play(low, pan=-1.0)
        mixer.play(low, pan=-1.0)
    out = np.empty((64, 2), np.float32)
    mixer.mix(out)
    # left: 1.4 - 4 * 0.7 * sqrt(2) -> -1; right: 1.4 - 0 -> 1
    np.testing.assert_array_equal(out, np.tile([-1.0, 1.0], (64, 1)).astype(np.float32))
    mixer.master = 0.25
    for _ in range(2):
        mixer.play(loud)
    mixer.mix(out)
    np.testing.assert_allclose(out, 0.35, atol=1e-7)  # 0.25 * 1.4: under full scale


def test_polyphony_steals_the_oldest_voice_of_the_sound_and_max_voices_the_oldest_of_all(
) -> None:
    shot, hum = known_sound(10, 10_000, polyphony=3), known_sound(11, 10_000, polyphony=8)
    mixer = Mixer(RATE, max_voices=5)
    shots = [mixer.play(shot) for _ in range(3)]
    hums = [mixer.play(hum) for _ in range(2)]
    assert mixer.voices() == shots + hums
    fourth = mixer.play(shot)  # the sound's limit: its oldest goes
    assert shots[0].state is VoiceState.STOLEN
    assert mixer.voices() == [*shots[1:], *hums, fourth]
    third_hum = mixer.play(hum)  # the mixer's limit: the oldest of all, a shot, goes
    assert shots[1].state is VoiceState.STOLEN
    assert mixer.voices() == [shots[2], *hums, fourth, third_hum]
    shot.polyphony = 1  # lowered while playing: the next play leaves only itself
    last = mixer.play(shot)
    assert shots[2].state is fourth.state is VoiceState.STOLEN
    assert mixer.voices() == [*hums, third_hum, last]
    assert [v.playing for v in hums] == [True, True]


def test_stop_of_an_ended_voice_is_a_no_op_and_stop_all_silences() -> None:
    blip = known_sound(12, 10)
    mixer = Mixer(RATE)
    voice = mixer.play(blip)
    mix_blocks(mixer, [32], {})
    assert voice.state is VoiceState.FINISHED
    mixer.stop(voice)
    assert voice.state is VoiceState.FINISHED
    voices = [mixer.play(blip) for _ in range(3)]
    music = mixer.play_music(known_sound(13, 50))
    mixer.stop_all()
    assert [x.state for x in [*voices, music]] == [VoiceState.STOPPED] * 4
    assert not mix_blocks(mixer, [64], {}).any()


class Session:
    """A random session on a mixer, followed by the reference: who plays, from which frame to
    which, by the stated rules (polyphony and ``max_voices`` steal the oldest)."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.sounds = [known_sound(int(rng.integers(1 << 30)), int(rng.integers(1, 400)),
                                   polyphony=int(rng.integers(1, 4))) for _ in range(3)]
        self.max_voices = int(rng.integers(1, 6))
        self.mixer = Mixer(RATE, max_voices=self.max_voices)
        self.live: list[dict] = []  # oldest first
        self.done: list[dict] = []
        self.masters: list[tuple[int, float]] = [(0, 1.0)]

    def finish(self, frame: int) -> None:
        for voice in [x for x in self.live if x["start"] + x["sound"].frames <= frame]:
            self.cut(voice, voice["start"] + voice["sound"].frames)

    def cut(self, voice: dict, frame: int) -> None:
        self.live.remove(voice)
        self.done.append({**voice, "end": frame})

    def act(self, frame: int) -> None:
        """Zero to three random calls at the start of a block."""
        rng, mixer = self.rng, self.mixer
        self.finish(frame)
        for _ in range(int(rng.integers(0, 4))):
            choice, sound = rng.random(), self.sounds[int(rng.integers(3))]
            if choice < 0.6:
                gain, pan = float(rng.uniform(0, 1.5)), float(rng.uniform(-1, 1))
                alike = [x for x in self.live if x["sound"] is sound]
                for voice in alike[:max(0, len(alike) + 1 - sound.polyphony)]:
                    self.cut(voice, frame)
                if len(self.live) >= self.max_voices:
                    self.cut(self.live[0], frame)
                self.live.append({"sound": sound, "start": frame, "gain": gain,
                                  "pan": pan_gains(pan), "handle": mixer.play(sound, gain, pan)})
            elif choice < 0.8 and self.live:
                voice = self.live[int(rng.integers(len(self.live)))]
                mixer.stop(voice["handle"])
                self.cut(voice, frame)
            elif choice < 0.9:
                mixer.stop(sound)
                for voice in [x for x in self.live if x["sound"] is sound]:
                    self.cut(voice, frame)
            else:
                mixer.master = float(rng.uniform(0, 2))
                self.masters.append((frame, mixer.master))

    def expected(self, total: int) -> np.ndarray:
        self.finish(total)
        pieces = [(x["sound"], x["start"], x["end"], 0, x["gain"], x["pan"], False)
                  for x in [*self.done, *({**x, "end": total} for x in self.live)]]
        master = np.ones(total)
        for frame, value in self.masters:
            master[frame:] = value
        return reference(total, pieces, master)


def test_random_sessions_match_the_interval_reference() -> None:
    """Random plays, stops, stops of a sound, master changes over random block sizes."""
    rng = np.random.default_rng(seed(901))
    for _ in range(cases(long=200, bounded=12)):
        session = Session(rng)
        sizes = [int(rng.integers(1, 300)) for _ in range(int(rng.integers(5, 25)))]
        got = mix_blocks(session.mixer, sizes, dict.fromkeys(range(len(sizes)), session.act))
        np.testing.assert_allclose(got, session.expected(len(got)), atol=TOLERANCE)
        assert session.mixer.voices() == [x["handle"] for x in session.live]


def test_bad_arguments_are_refused_with_their_names() -> None:
    blip = known_sound(14, 10)
    mixer = Mixer(RATE)
    with pytest.raises(ValueError, match=r"pan must be in \[-1, 1\]"):
        mixer.play(blip, pan=1.5)
    with pytest.raises(ValueError, match="volume must be a finite number >= 0"):
        mixer.play(blip, volume=float("nan"))
    with pytest.raises(ValueError, match="master volume must be"):
        mixer.master = -1
    with pytest.raises(ValueError, match="known14: polyphony must be an int >= 1"):
        blip.polyphony = 0
    other = Sound(np.zeros((4, 2), np.float32), 44100, name="slow")
    with pytest.raises(ValueError, match="slow: the sound is at 44100 Hz and the mixer at 48000"):
        mixer.play(other)
    with pytest.raises(ValueError, match=r"out must be float32 \(frames, 2\)"):
        mixer.mix(np.zeros((4, 2)))
    assert mixer.voices() == []
