"""Live streams: frames from a video, an image folder or a camera, processed one by one."""

from garment_perception.live.loop import FrameResult, LiveLoop
from garment_perception.live.sources import open_source
from garment_perception.live.towel import TowelFrame, TowelLoop

__all__ = ["FrameResult", "LiveLoop", "TowelFrame", "TowelLoop", "open_source"]
