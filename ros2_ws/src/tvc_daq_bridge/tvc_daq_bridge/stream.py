"""Streaming decoder: arbitrary byte chunks in, intact frames out, never raises.

The byte stream is cut at every 0x00 delimiter (``bytes.split``, C speed);
each non-empty piece is one candidate frame, COBS-decoded and checked by
:func:`.protocol.decode_packet`.  A piece that fails any check is discarded
and counted; decoding resumes at the next delimiter, so a corruption costs at
most the frame it hits.  A run of more than ``MAX_WIRE`` bytes without a
delimiter (line noise, wrong baud rate) is dropped as it arrives, so memory
stays bounded, and the decoder resumes after the next delimiter.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from cobs import cobs

from .protocol import (DELIMITER, MAX_WIRE, SEQ_MODULO, Frame, FrameError, decode_packet)


@dataclass
class DecoderStats:
    """Cumulative counters of a :class:`StreamDecoder`.

    Attributes
    ----------
    frames : int
        Intact frames returned.
    bytes : int
        Bytes fed.
    crc_errors : int
        Pieces that COBS-decoded but failed the CRC.
    framing_errors : int
        Pieces that are not valid COBS (a corrupted code byte, a stray 0x00 inside a frame).
    format_errors : int
        CRC-valid packets with a wrong version, type, length or field range.
    overflows : int
        Runs longer than ``MAX_WIRE`` bytes without a delimiter.
    resyncs : int
        Times the decoder discarded bytes and resumed at the next delimiter
        (every rejected piece and every overflow).
    bytes_discarded : int
        Bytes thrown away by those resyncs.
    seq_gaps : int
        Frames missing according to the sequence numbers.
    gap_events : int
        Places where at least one frame was missing.
    seq_out_of_order : int
        Frames whose ``seq`` did not advance (duplicate, reordered, or the peer restarted).
    unexpected_type : int
        Intact frames of a type this decoder does not accept.
    """

    frames: int = 0
    bytes: int = 0
    crc_errors: int = 0
    framing_errors: int = 0
    format_errors: int = 0
    overflows: int = 0
    resyncs: int = 0
    bytes_discarded: int = 0
    seq_gaps: int = 0
    gap_events: int = 0
    seq_out_of_order: int = 0
    unexpected_type: int = 0

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


class StreamDecoder:
    """Incremental frame decoder with error and sequence accounting.

    Parameters
    ----------
    accept : tuple of type, optional
        Frame classes to return (e.g. ``(SensorFrame,)``); others are counted
        in ``unexpected_type`` and dropped.  All types when omitted.
    """

    def __init__(self, accept: tuple | None = None):
        self._accept = accept
        self._pending = b''
        self._skipping = False      # inside an overflowed run: drop up to the next delimiter
        self._last_seq: dict = {}
        self.stats = DecoderStats()

    def reset(self) -> None:
        """Forget buffered bytes and sequence history (a new connection); keep the counters."""
        self._pending = b''
        self._skipping = False
        self._last_seq.clear()

    def feed(self, data: bytes) -> list[Frame]:
        """Consume ``data`` (any length, any content) and return the frames it completed."""
        st = self.stats
        st.bytes += len(data)
        pieces = (self._pending + data).split(DELIMITER) if self._pending else data.split(DELIMITER)
        self._pending = pieces.pop()
        out: list[Frame] = []
        for piece in pieces:
            if self._skipping:          # tail of an overflowed run, already counted
                self._skipping = False
                st.bytes_discarded += len(piece)
                continue
            if piece:
                frame = self._piece(piece)
                if frame is not None:
                    out.append(frame)
        if len(self._pending) > MAX_WIRE:
            if not self._skipping:
                st.overflows += 1
                st.resyncs += 1
            st.bytes_discarded += len(self._pending)
            self._pending = b''
            self._skipping = True
        return out

    def _piece(self, piece: bytes) -> Frame | None:
        st = self.stats
        try:
            frame = decode_packet(cobs.decode(piece))
        except cobs.DecodeError:
            st.framing_errors += 1
            return self._discard(piece)
        except FrameError as exc:
            if exc.kind == 'crc':
                st.crc_errors += 1
            else:
                st.format_errors += 1
            return self._discard(piece)
        if self._accept is not None and not isinstance(frame, self._accept):
            st.unexpected_type += 1
            return None
        self._sequence(type(frame), frame.seq)
        st.frames += 1
        return frame

    def _discard(self, piece: bytes) -> None:
        self.stats.resyncs += 1
        self.stats.bytes_discarded += len(piece)
        return None

    def _sequence(self, kind: type, seq: int) -> None:
        last = self._last_seq.get(kind)
        self._last_seq[kind] = seq
        if last is None:
            return
        step = (seq - last) % SEQ_MODULO
        if step == 1:
            return
        if 0 < step < SEQ_MODULO // 2:
            self.stats.seq_gaps += step - 1
            self.stats.gap_events += 1
        else:
            self.stats.seq_out_of_order += 1
