"""HID bits the 1056 needs: report lengths from its report descriptor, and the request constants.

The vendor library finds the lengths with a byte pattern (a Report Count item just before an
Input or Output main item). Here the descriptor is walked item by item, which gives the same
answer on the 1056's 32-byte descriptor and does not misread a data byte as an item prefix.
"""

from __future__ import annotations

from dataclasses import dataclass

# Standard and HID class requests (USB 2.0 §9.4, HID 1.11 §7.1–7.2)
GET_DESCRIPTOR = 0x06
REQUEST_TYPE_GET_INTERFACE_DESCRIPTOR = 0x81  # device-to-host, standard, interface
REQUEST_TYPE_GET_DEVICE_DESCRIPTOR = 0x80
REPORT_DESCRIPTOR_TYPE = 0x22
HID_DESCRIPTOR_TYPE = 0x21
STRING_DESCRIPTOR_TYPE = 0x03
SET_REPORT = 0x09
REQUEST_TYPE_SET_REPORT = 0x21  # host-to-device, class, interface
OUTPUT_REPORT = 0x02
CONTROL_TIMEOUT_MS = 500

_MAIN_INPUT, _MAIN_OUTPUT, _MAIN_FEATURE = 0x80, 0x90, 0xB0
_GLOBAL_REPORT_SIZE, _GLOBAL_REPORT_COUNT, _GLOBAL_REPORT_ID = 0x74, 0x94, 0x84


@dataclass(frozen=True)
class ReportLengths:
    """Bytes per report as the descriptor declares them (no report-ID byte on the 1056)."""

    input_bytes: int | None
    output_bytes: int | None


def parse_report_lengths(descriptor: bytes) -> ReportLengths:
    """Total Input and Output report sizes in bytes from a HID report descriptor. Never raises."""
    descriptor = bytes(descriptor)
    report_size_bits = 8
    report_count = 0
    input_bits = output_bits = 0
    seen_input = seen_output = False
    at = 0
    while at < len(descriptor):
        prefix = descriptor[at]
        if prefix == 0xFE:  # long item: skip its data
            if at + 1 >= len(descriptor):
                break
            at += 3 + descriptor[at + 1]
            continue
        size = (0, 1, 2, 4)[prefix & 0x03]
        data = descriptor[at + 1 : at + 1 + size]
        value = int.from_bytes(data, "little") if data else 0
        tag = prefix & 0xFC
        if tag == _GLOBAL_REPORT_SIZE:
            report_size_bits = value
        elif tag == _GLOBAL_REPORT_COUNT:
            report_count = value
        elif tag == _MAIN_INPUT:
            input_bits += report_size_bits * report_count
            seen_input = True
        elif tag == _MAIN_OUTPUT:
            output_bits += report_size_bits * report_count
            seen_output = True
        at += 1 + size
    return ReportLengths(
        input_bits // 8 if seen_input else None, output_bits // 8 if seen_output else None
    )


def report_descriptor(input_bytes: int = 61, output_bytes: int = 8) -> bytes:
    """A 32-byte vendor-defined report descriptor like the 1056's (used by the fake device)."""
    return bytes(
        [
            0x06,
            0xA0,
            0xFF,  # Usage Page (vendor 0xFFA0)
            0x09,
            0x01,  # Usage (1)
            0xA1,
            0x01,  # Collection (Application)
            0x09,
            0x03,  # Usage (3)
            0x15,
            0x00,  # Logical Minimum (0)
            0x26,
            0xFF,
            0x00,  # Logical Maximum (255)
            0x75,
            0x08,  # Report Size (8 bits)
            0x95,
            input_bytes,  # Report Count
            0x81,
            0x02,  # Input (Data, Variable, Absolute)
            0x09,
            0x04,  # Usage (4)
            0x15,
            0x00,  # Logical Minimum (0)
            0x26,
            0xFF,
            0x00,  # Logical Maximum (255)
            0x95,
            output_bytes,  # Report Count
            0x91,
            0x02,  # Output (Data, Variable, Absolute)
            0xC0,  # End Collection
        ]
    )


def hid_descriptor(report_descriptor_length: int = 32) -> bytes:
    """The 9-byte HID class descriptor that follows the interface descriptor (bcdHID 1.10)."""
    return bytes(
        [
            0x09,
            HID_DESCRIPTOR_TYPE,
            0x10,
            0x01,
            0x00,
            0x01,
            REPORT_DESCRIPTOR_TYPE,
            report_descriptor_length & 0xFF,
            report_descriptor_length >> 8,
        ]
    )
