"""The work runs with the interpreter released, and a map can be shared between threads."""

import threading

import numpy as np

import drop_undistort as du


def test_apply_releases_the_interpreter_while_it_works(sample_photo, sample_drop):
    wm = sample_drop.warp_map(size=(512, 384), photo_size=(640, 480))
    results = []
    worker = threading.Thread(target=lambda: results.extend(wm.apply(sample_photo) for _ in range(10)))
    spins = 0
    worker.start()
    while worker.is_alive():
        spins += 1
    worker.join()
    assert len(results) == 10
    # Holding the interpreter, apply would let this loop run only between calls (a handful of spins).
    assert spins > 1000, spins


def test_one_map_applied_from_several_threads_gives_the_same_views(sample_photo, sample_drop):
    wm = sample_drop.warp_map(size=(96, 72), photo_size=(640, 480))
    expected = wm.apply(sample_photo)
    outputs = [None] * 4

    def work(i):
        outputs[i] = wm.apply(sample_photo)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert all(np.array_equal(o, expected) for o in outputs)
