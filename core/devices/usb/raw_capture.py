"""Raw USB captures (``--raw OUT.bin``): every packet with its host arrival time, replayable exactly.

A user with a strange device sends us this file; replaying it runs the very decoder and host
corrections the live driver ran, in the same order, so it reproduces what they saw.

Format (all little-endian):

- magic ``b"IMSCRAW1"`` (8 bytes)
- header: u32 length + that many bytes of UTF-8 JSON (format, device version, serial, model,
  NEG_GAIN flag, report lengths, start wall-clock time, app version)
- records until the end of the file, each: f64 host time in s (monotonic clock of the recording
  host), u8 kind, u16 payload length, payload:

  - kind 0: an interrupt IN packet as received (decoded)
  - kind 1: an output report sent by SET_REPORT (READCALIB)
  - kind 2: an event, UTF-8 JSON ``{"event": ...}``: ``disconnected``, ``reconnected``,
    ``zero_gyro``, ``gyro_offsets`` (``offsets_dps``), ``compass_correction`` (``phidget13`` or null)
  - kind 3: a data packet received while attaching, before the calibration packet, and discarded
    (the calibration packet itself is a kind 0 record)

A truncated last record (the recording was killed mid-write) is ignored, not an error.
"""

from __future__ import annotations

import json
import struct
import threading
import time
from pathlib import Path

from imuscope.core import __version__
from imuscope.core.devices.base import Device
from imuscope.core.calibration.phidget13 import Phidget13Correction
from imuscope.core.devices.host_corrections import HostCorrections
from imuscope.core.devices.usb.packets import StreamDecoder
from imuscope.core.errors import CalibrationError, LogFormatError
from imuscope.core.files.jsonio import loads_strict
from imuscope.core.samples import SampleBlock

MAGIC = b"IMSCRAW1"
RECORD_HEADER = struct.Struct("<dBH")
KIND_IN, KIND_OUT, KIND_EVENT, KIND_IN_DISCARDED = 0, 1, 2, 3


class RawCaptureWriter:
    """Appends records to a capture file. Thread-safe; a disk error stops it (see ``error``)."""

    def __init__(self, path, header: dict):
        self.path = Path(path)
        self.error: str | None = None
        self._lock = threading.Lock()
        self.records = 0
        header = {
            "format": "imuscope raw usb capture v1",
            "app_version": f"imuscope {__version__}",
            "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            **header,
        }
        text = json.dumps(header).encode("utf-8")
        self._file = open(self.path, "wb")
        self._file.write(MAGIC + struct.pack("<I", len(text)) + text)
        self._file.flush()

    def _write(self, host_time_s: float, kind: int, payload: bytes) -> None:
        with self._lock:
            if self._file is None or self.error:
                return
            try:
                self._file.write(
                    RECORD_HEADER.pack(float(host_time_s), kind, len(payload)) + payload
                )
                self.records += 1
            except OSError as exc:
                self.error = f"{self.path}: raw capture stopped: {exc}"

    def packet(self, host_time_s: float, data: bytes, discarded: bool = False) -> None:
        self._write(host_time_s, KIND_IN_DISCARDED if discarded else KIND_IN, bytes(data))

    def output_report(self, host_time_s: float, data: bytes) -> None:
        self._write(host_time_s, KIND_OUT, bytes(data))

    def event(self, host_time_s: float, event: str, **fields) -> None:
        self._write(host_time_s, KIND_EVENT, json.dumps({"event": event, **fields}).encode("utf-8"))

    def flush(self) -> None:
        with self._lock:
            if self._file is not None and not self.error:
                try:
                    self._file.flush()
                except OSError as exc:
                    self.error = f"{self.path}: raw capture stopped: {exc}"

    def close(self) -> None:
        with self._lock:
            if self._file is not None:
                try:
                    self._file.close()
                except OSError as exc:
                    self.error = self.error or f"{self.path}: {exc}"
                self._file = None


def read_capture(path):
    """(header dict, list of (host_time_s, kind, payload bytes)). LogFormatError if it is not a capture."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise LogFormatError(path, f"cannot read the capture: {exc.strerror or exc}") from exc
    if not data.startswith(MAGIC):
        raise LogFormatError(
            path, f"not an imuscope raw capture (expected the magic {MAGIC!r} at the start)"
        )
    if len(data) < len(MAGIC) + 4:
        raise LogFormatError(path, "the capture ends inside its header")
    (length,) = struct.unpack_from("<I", data, len(MAGIC))
    start = len(MAGIC) + 4
    try:
        header = loads_strict(data[start : start + length].decode("utf-8"), path)
    except UnicodeDecodeError as exc:
        raise LogFormatError(path, f"the capture header is not UTF-8 JSON: {exc}") from exc
    if not isinstance(header, dict):
        raise LogFormatError(path, "the capture header is not a JSON object")
    at = start + length
    records = []
    while at + RECORD_HEADER.size <= len(data):
        host_time_s, kind, size = RECORD_HEADER.unpack_from(data, at)
        at += RECORD_HEADER.size
        if at + size > len(data):
            break  # truncated tail
        if kind not in (KIND_IN, KIND_OUT, KIND_EVENT, KIND_IN_DISCARDED):
            raise LogFormatError(
                path,
                f"record {len(records) + 1} at byte {at - RECORD_HEADER.size} has unknown kind {kind}",
            )
        payload = data[at : at + size]
        if kind == KIND_EVENT:
            payload = _parse_event(path, payload, at - RECORD_HEADER.size)
        records.append((host_time_s, kind, payload))
        at += size
    return header, records


def _parse_event(path, payload: bytes, offset: int) -> dict:
    """An event record's JSON, checked here so that replaying can never trip over it."""
    where = f"event record at byte {offset}"
    try:
        event = loads_strict(payload.decode("utf-8"), path)
    except (UnicodeDecodeError, LogFormatError) as exc:
        raise LogFormatError(path, f"{where} is not valid JSON") from exc
    if not isinstance(event, dict) or not isinstance(event.get("event"), str):
        raise LogFormatError(path, f"{where} has no event name")
    try:
        if event["event"] == "gyro_offsets":
            offsets = [float(v) for v in event["offsets_dps"]]
            if len(offsets) != 3:
                raise ValueError("offsets_dps needs 3 values")
        elif event["event"] == "compass_correction" and event.get("phidget13") is not None:
            Phidget13Correction.from_phidget13(event["phidget13"])
    except (KeyError, TypeError, ValueError, CalibrationError) as exc:
        raise LogFormatError(path, f"{where} ({event['event']}): {exc}") from exc
    return event


class CaptureReplay:
    """Decodes a capture's records in order, exactly as the driver did live."""

    def __init__(self, header: dict):
        self.header = header
        self.decoder = StreamDecoder(neg_gain=bool(header.get("neg_gain", False)))
        self.corrections = HostCorrections()

    def feed(self, records) -> SampleBlock | None:
        """Records → corrected samples; events between packets take effect where they were recorded."""
        blocks = []
        packets, times = [], []

        def flush():
            if packets:
                blocks.append(self.corrections.apply(self.decoder.feed_many(packets, times)))
                packets.clear()
                times.clear()

        for host_time_s, kind, payload in records:
            if kind == KIND_IN:
                packets.append(payload)
                times.append(host_time_s)
            elif kind == KIND_EVENT:
                flush()
                self._event(payload)
        flush()
        blocks = [b for b in blocks if b is not None and len(b)]
        return SampleBlock.concat(blocks) if blocks else None

    def _event(self, event: dict) -> None:
        kind = event.get("event")
        if kind == "reconnected":
            self.decoder.mark_reconnect()
        elif kind == "zero_gyro":
            self.corrections.zeroer.start()
        elif kind == "gyro_offsets":
            self.corrections.zeroer.set_offsets(event["offsets_dps"])
        elif kind == "compass_correction":
            params = event.get("phidget13")
            self.corrections.compass = (
                Phidget13Correction.identity()
                if params is None
                else Phidget13Correction.from_phidget13(params)
            )


def replay_capture(path) -> SampleBlock:
    """Every sample a capture holds, decoded and corrected as the live driver delivered them."""
    header, records = read_capture(path)
    block = CaptureReplay(header).feed(records)
    return block if block is not None else SampleBlock.empty()


class CaptureDevice(Device):
    """A capture presented as a device (``usbcapture://PATH``): not paced, ``chunk_records`` per read."""

    def __init__(self, url: str, path, chunk_records: int = 256):
        super().__init__(url)
        self.path = Path(path)
        self.chunk_records = chunk_records
        self.info.is_live = False

    def _open(self) -> None:
        header, self._records = read_capture(self.path)
        self._replay = CaptureReplay(header)
        self._position = 0
        self.info.serial = str(header.get("serial", ""))
        self.info.firmware = str(header.get("version", ""))
        self.info.name = header.get("name", self.info.name)

    def _read(self, timeout_s: float) -> SampleBlock | None:
        if self._position >= len(self._records):
            if not self.exhausted:
                self.exhausted = True
                self.emit("end", f"end of capture {self.path.name}")
            return None
        chunk = self._records[self._position : self._position + self.chunk_records]
        self._position += len(chunk)
        for _, kind, payload in chunk:
            if kind == KIND_EVENT:
                event = payload["event"]
                if event in ("disconnected", "reconnected"):
                    self.emit(event, f"recorded {event}", self._replay.decoder.last_time_s)
        block = self._replay.feed(chunk)
        for name, value in self._replay.decoder.counters.items():
            setattr(self.counters, name, value)
        return block

    def _close(self) -> None:
        self._records = []


def open_capture(path, url: str | None = None) -> CaptureDevice:
    """A (not yet open) device replaying the capture at ``path``."""
    return CaptureDevice(url or f"usbcapture://{path}", path)


def open_capture_url(url: str, query: dict, target: str) -> CaptureDevice:
    """Registry factory for ``usbcapture://PATH``."""
    return open_capture(target, url)
