"""The audio plugin: the ``Audio`` resource, and the sink the mix goes to from startup on.

The sink: the one given to the plugin; else a ``NullSink`` when the App is headless (``sinewy
run --headless``, tests); else miniaudio's playback device, or a ``NullSink`` when none opens.
Without a device the plugin says so once, in one warning of the ``sinewy.audio`` logger; the
game's code is the same either way (its voices start, end and are stolen with the clock).
"""

from __future__ import annotations

import logging

from sinewy.audio.audio import Audio
from sinewy.audio.mixer import DEFAULT_MAX_VOICES, DEFAULT_RATE, Mixer
from sinewy.audio.sink import AudioDeviceError, DeviceSink, NullSink
from sinewy.core.app import App, Order, Stage
from sinewy.core.plugin import Plugin, hookimpl
from sinewy.core.watch import watch_file

log = logging.getLogger("sinewy.audio")


class AudioPlugin(Plugin):
    """Sound effects and music for an App.

    ``sink``: where the mix goes (a ``NullSink`` or ``DeviceSink``; default: see the module
    doc); ``rate``: the mixer's sample rate in Hz; ``max_voices``: effect voices at once;
    ``buffer_ms``: the device's period (its latency).
    """

    name = "audio"
    distribution = "sinewy-audio"

    def __init__(self, sink: NullSink | DeviceSink | None = None, *, rate: int = DEFAULT_RATE,
                 max_voices: int = DEFAULT_MAX_VOICES, buffer_ms: int = 20) -> None:
        self.sink = sink
        self.rate = rate
        self.max_voices = max_voices
        self.buffer_ms = buffer_ms
        self._audio: Audio | None = None
        self._active: NullSink | DeviceSink | None = None

    @hookimpl
    def sinewy_build(self, app: App) -> None:
        self._audio = Audio(Mixer(self.rate, max_voices=self.max_voices), app.resolve_path,
                            lambda path, reload: watch_file(app, path, reload, what="sound"))
        app.insert_resource(self._audio)
        app.add_system(self._pump, Stage.RENDER, order=Order.LATE)

    @hookimpl
    def sinewy_startup(self, app: App) -> None:
        self._active = self._open_sink(app)
        self._audio.output = self._active.name

    @hookimpl
    def sinewy_shutdown(self, app: App) -> None:
        sink, self._active = self._active, None
        if sink is not None:
            sink.close()
        if self._audio is not None:
            self._audio.stop_all()

    def _pump(self, app: App) -> None:
        self._active.pump(app.time.elapsed)

    def _open_sink(self, app: App) -> NullSink | DeviceSink:
        mixer = self._audio.mixer
        if self.sink is not None:
            self.sink.open(mixer)
            return self.sink
        reason = "the App is headless"
        if not app.headless:
            device = DeviceSink(buffer_ms=self.buffer_ms)
            try:
                device.open(mixer)
                return device
            except AudioDeviceError as error:
                reason = str(error)
        log.warning("sinewy audio: no audio device (%s): sounds are mixed into a null sink, "
                    "silently", reason)
        null = NullSink()
        null.open(mixer)
        return null
