"""The game's sounds: synthesised by the project (pitch and shape measured with an FFT), played
at their moments of the game, and heard on the side where they happen."""

from __future__ import annotations

import numpy as np
import pytest
from driving import body, entities, fleet, place, playing, run_until
from invaders.sounds import RATE, Sounds, synthesise
from invaders.world import SAUCER_Y, SHOT, Cannon, Game, Saucer, Screen, Shot, spawn_body
from sinewy.audio import Audio, AudioPlugin, NullSink, VoiceState

NOTES = {"beat0": 110.0, "beat1": 98.0, "beat2": 87.31, "beat3": 82.41}  # A2 G2 F2 E2


def pitch(samples: np.ndarray) -> float:
    """The strongest frequency of ``samples`` (Hz), from a zero-padded FFT."""
    spectrum = np.abs(np.fft.rfft(samples * np.hanning(len(samples)), n=1 << 20))
    return float(np.argmax(spectrum) * RATE / (1 << 20))


def test_the_sounds_are_made_by_the_game() -> None:
    sounds = synthesise()
    assert set(sounds) == {"shoot", "hit", "explosion", "saucer", "saucer_hit", *NOTES}
    for name, (samples, volume, polyphony) in sounds.items():
        assert samples.dtype == np.float32 and samples.ndim == 1, name
        assert abs(float(np.abs(samples).max()) - 1) < 1e-6, name  # peak 1: volume sets it
        assert abs(samples[0]) < 0.05 and abs(samples[-1]) < 0.05, name  # no click
        assert 0 < volume <= 1 and polyphony >= 1
    for name, note in NOTES.items():
        assert abs(pitch(sounds[name][0]) - note) < 1.0, (name, pitch(sounds[name][0]))
    shoot = sounds["shoot"][0]
    assert pitch(shoot[:1500]) > 2 * pitch(shoot[-3000:])  # a falling zap
    # the warble lasts the saucer's flight across: 256 units at one a step, 60 steps a second
    assert abs(len(sounds["saucer"][0]) / RATE - 256 / 60) < 0.01
    assert 520 < pitch(sounds["saucer"][0]) < 780


@pytest.fixture
def played(monkeypatch) -> list[tuple[str, float]]:
    """Every sound the game starts: (name, pan)."""
    found: list[tuple[str, float]] = []
    play = Audio.play

    def spy(self, sound, volume=1.0, pan=0.0):
        found.append((sound.name, pan))
        return play(self, sound, volume, pan)

    monkeypatch.setattr(Audio, "play", spy)
    return found


@pytest.mark.gl
def test_sounds_play_at_their_moments(invaders, played) -> None:
    app, keys = playing(invaders)
    place(app, entities(app, Cannon)[0], 40)  # under a shield: no bomb reaches it
    beats, before = [], None
    for _ in range(300):  # the march: one note a move, the four in turn
        app.update()
        now = fleet(app)
        if before is not None and not np.array_equal(now, before):
            beats.append(played[-1][0])
        before = now
    assert beats[:6] == ["beat0", "beat1", "beat2", "beat3", "beat0", "beat1"]
    assert [name for name, _ in played] == beats  # nothing else made a sound
    del played[:]
    place(app, entities(app, Cannon)[0], 62)
    keys.tap("space")
    run_until(app, lambda: entities(app, Shot), 5)
    assert ("shoot", pytest.approx((62 / 224 * 2 - 1) * 0.7)) in played
    score = app.resource(Game).score
    run_until(app, lambda: app.resource(Game).score > score, 120)
    assert "hit" in [name for name, _ in played]
    game = app.resource(Game)
    game.saucer_timer = 1
    run_until(app, lambda: entities(app, Saucer), 5)
    assert "saucer" in [name for name, _ in played]
    voice = app.resource(Sounds).audio.voices()[-1]
    assert voice.sound.name == "saucer" and voice.playing
    pans = []
    for _ in range(60):  # it flies in from a side: its sound follows it across
        app.update()
        pans.append(voice.pan)
    assert abs(pans[-1] - pans[0]) > 0.2 and pans in (sorted(pans), sorted(pans)[::-1])
    run_until(app, lambda: not entities(app, Saucer), 400)
    assert not voice.playing  # it left: its sound ended with it
    game.saucer_timer = 1  # another, shot down as it comes in
    run_until(app, lambda: entities(app, Saucer), 5)
    voice = app.resource(Sounds).audio.voices()[-1]
    for _ in range(40):
        app.update()
    for shot in entities(app, Shot):
        app.despawn(shot)
    x = float(body(app, entities(app, Saucer)[0])[0])
    spawn_body(app, Shot(), "shot", (x, SAUCER_Y - 8), (0, 4), SHOT)
    run_until(app, lambda: not entities(app, Saucer), 5)
    assert voice.state is VoiceState.STOPPED and played[-1][0] == "saucer_hit"


@pytest.mark.gl
def test_a_shot_is_heard_on_the_cannons_side(invaders) -> None:
    mixed: list[np.ndarray] = []
    app, keys = playing(invaders, plugins=[AudioPlugin(NullSink(lambda block: mixed.append(
        block.copy())))])
    app.resource(Game).pause = 10**6  # the fleet stands still: no march notes
    balance = []
    for x in (20, 204):
        place(app, entities(app, Cannon)[0], x)
        run_until(app, lambda: not entities(app, Shot), 200)
        for _ in range(20):
            app.update()
        mixed.clear()
        keys.tap("space")
        for _ in range(12):
            app.update()
        left, right = np.square(np.concatenate(mixed)).sum(axis=0)
        balance.append(left / right)
    assert balance[0] > 4 and balance[1] < 1 / 4, balance
    assert app.state(Screen) is Screen.PLAYING
