"""The pipeline's messages: every one a NamedTuple, and what `send` puts on a pipe is what
`receive` gives back (its type, fields and FrameItems), as plain tuples on the wire."""

from __future__ import annotations

import multiprocessing as mp
import pickle

from windscout.flight import messages as m

ITEM = m.FrameItem(7, 1, [1.0, 2.0, 30.0], tuple(float(i) for i in range(9)))
TEL = tuple(float(i) for i in range(16))
EXAMPLES = [
    m.Begin(1, 0.5, 2, {"seed": 3}, [31.0, 31.0, 30.0]),
    m.Leg(2, [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]], 22.0, ("segmentation",), 60.0),
    m.Stop(-1), m.NewFlight(1), m.Ready(1, TEL), m.Error(2, "timeout", "TimeoutError: slow"),
    m.Frame(2, ITEM), m.LegEnd(2, [ITEM._replace(rotation=None)], TEL, 0.01),
    m.Detections(2, [[1.0, 2.0]], 1, 0.002, None, 0.01, 3),
]


def test_every_message_is_a_named_tuple_and_has_an_example():
    assert all(issubclass(kind, tuple) and hasattr(kind, "_fields") for kind in m.MESSAGES)
    assert [type(msg) for msg in EXAMPLES] == list(m.MESSAGES)


def test_a_message_comes_out_of_the_pipe_as_it_went_in():
    receiver, sender = mp.Pipe(duplex=False)
    for msg in EXAMPLES:
        m.send(sender, msg)
        got = m.receive(receiver)
        assert type(got) is type(msg) and got == msg
    got = m.receive(receiver) if receiver.poll() else None
    assert got is None
    m.send(sender, EXAMPLES[7])
    assert all(type(i) is m.FrameItem for i in m.receive(receiver).items)


def test_the_wire_holds_no_class_names():
    receiver, sender = mp.Pipe(duplex=False)
    for msg in EXAMPLES:
        m.send(sender, msg)
        raw = receiver.recv_bytes()
        assert b"windscout" not in raw
        assert type(pickle.loads(raw)) is tuple
