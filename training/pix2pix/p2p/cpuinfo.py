"""What /proc/cpuinfo says of this CPU (Linux; empty elsewhere): its vendor
and whether it computes bf16 natively, as the Rust service decides
(src/generator/backend.rs)."""

from __future__ import annotations


def _field(name: str) -> str:
    """The first processor's value of `name`, or "" if there is none."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                key, sep, value = line.partition(":")
                if sep and key.strip() == name:
                    return value.strip()
    except OSError:
        pass
    return ""


def vendor() -> str:
    return _field("vendor_id") or "unknown"


def has_native_bf16() -> bool:
    flags = _field("flags").split()
    return "avx512_bf16" in flags or "amx_bf16" in flags
