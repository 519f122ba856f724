"""Joining a Ray cluster from the command line: an address that does not answer is refused in one line at once,
instead of ``ray.init`` waiting on it with no message."""

from __future__ import annotations

import argparse
import socket

CONNECT_TIMEOUT_S = 5.0


def ray_address(text: str) -> str:
    """argparse type of ``--address``: ``HOST:PORT`` (or ``ray://HOST:PORT``) of a Ray head that accepts a TCP
    connection within CONNECT_TIMEOUT_S, or ``auto`` (the cluster this machine belongs to)."""
    if text == "auto":
        return text
    host, _, port = text.removeprefix("ray://").rpartition(":")
    if not host or not port.isdigit() or not 1 <= int(port) <= 65535:
        raise argparse.ArgumentTypeError(
            f"must be HOST:PORT of a Ray head (such as 10.0.0.5:6379) or 'auto', got {text!r}"
        )
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=CONNECT_TIMEOUT_S):
            pass
    except OSError as exc:
        raise argparse.ArgumentTypeError(
            f"no Ray head answers at {text} within {CONNECT_TIMEOUT_S:g} s ({exc.strerror or exc}): start it with "
            "'ray start --head' there, or leave --address out for a local Ray"
        ) from None
    return text
