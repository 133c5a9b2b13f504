"""sinewy audio: sound effects and a music loop from WAV or OGG files, or from samples made in
code (``sinewy.audio.synth``), mixed by numpy (volume, constant-power pan, polyphony with
stealing, a seamless music loop) and played through miniaudio's device, or a null sink where
there is none.

The public names are exported here and imported on first use (``from sinewy.audio import
Audio``); the plugin class is ``AudioPlugin``; game systems use the ``Audio`` resource.
"""

from sinewy.core.exports import exports

__getattr__, __dir__, __all__ = exports(__name__, {
    "plugin": ["AudioPlugin"],
    "audio": ["Audio"],
    "mixer": ["Mixer", "Voice", "VoiceState", "pan_gains"],
    "sound": ["Sound", "SoundFileError"],
    "sink": ["AudioDeviceError", "DeviceSink", "NullSink"],
})
