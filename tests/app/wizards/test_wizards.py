"""Calibration wizards driven on the simulator (a live ring and a log played through replay://),
to a saved profile, including the refusal paths. Real OpenGL under Xvfb."""

from __future__ import annotations

import numpy as np
import pytest

from imuscope.core.calibration.profiles import load_profile
from imuscope.core.session.ringbuffer import SampleRing
from imuscope.core.samples import SampleBlock
from imuscope.core.simulator import ErrorModel, simulate

pytestmark = pytest.mark.gui

HARD_IRON = (0.15, -0.08, 0.1)
ERRORS = ErrorModel(hard_iron_gauss=HARD_IRON, compass_delay_ms=12.0)


def tumble_then_rotate(seed: int = 3) -> SampleBlock:
    """The simulator's tumble misses the poles; its per-axis rotations fill them."""
    tumble = simulate("calibration-tumble", None, seed=seed, errors=ERRORS)
    rotate = simulate("rotate", None, seed=seed, errors=ERRORS)
    rotate.time_s = rotate.time_s + tumble.time_s[-1] + 0.004
    return SampleBlock.concat([tumble, rotate])


class FakeDevice:
    class info:
        serial = "301234"
        kind = "usb"

    def __init__(self):
        self.params = None

    def set_compass_correction(self, params):
        self.params = params


def log_file(tmp_path, block: SampleBlock, name: str = "log.csv"):
    """The block as a CSV v1 log, written by the project's own writer: what a wizard replays."""
    from imuscope.core.logs import CsvV1Writer

    path = tmp_path / name
    with CsvV1Writer(
        path, {"device": "PhidgetSpatial 3/3/3 1056", "data_interval_ms": 4}
    ) as writer:
        writer.write(block)
    return path


def played(tmp_path, block: SampleBlock, **options):
    """A wizard's feed of the block's log, played through replay:// (``options``: LogPlayback's)."""
    from imuscope.app.wizards.feed import WizardFeed
    from imuscope.core.session.log_playback import LogPlayback

    return WizardFeed(LogPlayback(log_file(tmp_path, block), **options))


def feed_ring(ring: SampleRing, block: SampleBlock, seconds: float = 1.0):
    """What the reader thread does: append the block in chunks."""
    step = int(seconds / 0.004)
    for start in range(0, len(block), step):
        ring.on_block(block.take(slice(start, start + step)))
        yield


def test_compass_wizard_live_ring_to_saved_profile_and_device(
    qtbot, qt_warnings, tmp_path, monkeypatch
):
    from imuscope.app.wizards import open_compass_wizard

    ring = SampleRing(250 * 60)
    device = FakeDevice()
    wizard = open_compass_wizard(None, ring, device=device)
    qtbot.addWidget(wizard)
    wizard.timer.stop()  # drive the pulls by hand: one tick per second of data
    first_at = {}
    for i, _ in enumerate(feed_ring(ring, tumble_then_rotate())):
        wizard._last_fit = 0.0
        wizard.tick()
        first_at.setdefault(wizard.capture.model, i)
    # an offset first, the soft iron once enough of the sphere was seen
    assert 5 < first_at["hard-iron"] < first_at["full"] and first_at["full"] > 20
    assert wizard.capture.model == "full" and wizard.gate_label.text().startswith(
        "Full calibration"
    )
    assert wizard.save_button.isEnabled()
    assert len(wizard.capture.mag) <= 650 and wizard.capture.readings_seen > 20000
    assert wizard.save(), wizard.status.text()
    profile = load_profile("301234")
    assert np.linalg.norm(np.array(profile["compass"]["offset_gauss"]) - HARD_IRON) < 0.005
    assert wizard.apply_to_device()
    assert device.params["magField"] == pytest.approx(profile["compass"]["field_gauss"])
    wizard.corrected_button.setChecked(False)  # raw view redraws without error
    wizard.raw_button.setChecked(True)
    # writing where it cannot: the status says so, nothing is raised into Qt's event loop
    in_the_way = tmp_path / "a-file"
    in_the_way.write_text("x")
    assert not wizard.export(in_the_way / "cal.json")
    assert (
        "Not exported" in wizard.status.text()
        and str(in_the_way / "cal.json") in wizard.status.text()
    )
    assert wizard.export(tmp_path / "cal.json") and "Exported" in wizard.status.text()
    import imuscope.core.calibration.profiles

    def full_disk(profile):
        raise OSError(28, "No space left on device", str(profile.path or "profile.json"))

    monkeypatch.setattr(imuscope.core.calibration.profiles, "save_profile", full_disk)
    assert (
        not wizard.save()
        and "Not saved" in wizard.status.text()
        and "No space left" in wizard.status.text()
    )
    wizard.close()


def test_compass_wizard_on_a_loaded_log_refuses_a_partial_capture(qtbot, qt_warnings, tmp_path):
    from imuscope.app.wizards import open_compass_wizard

    block = simulate("calibration-tumble", None, seed=3, errors=ERRORS).slice_time(0, 8)
    wizard = open_compass_wizard(None, log_file(tmp_path, block), serial="partial")
    qtbot.addWidget(wizard)
    qtbot.waitUntil(lambda: wizard.feed.exhausted and not wizard.timer.isActive(), timeout=20000)
    assert not wizard.capture.accepted and not wizard.save_button.isEnabled()
    assert not wizard.save()
    assert "Refused" in wizard.status.text() and "coverage" in wizard.status.text()
    assert load_profile("partial")["compass"] is None
    assert not wizard.export(tmp_path / "cal.json") and not (tmp_path / "cal.json").exists()
    wizard.close()


def test_compass_wizard_on_a_log_without_a_compass_says_so_once(qtbot, qt_warnings, tmp_path):
    from imuscope.app.wizards import open_compass_wizard

    block = simulate("rotate", 6.0, seed=3)
    six_axis = SampleBlock(
        time_s=block.time_s, acc_g=block.acc_g, gyro_dps=block.gyro_dps
    )  # like x-io's walk
    wizard = open_compass_wizard(None, log_file(tmp_path, six_axis), serial="no-compass")
    qtbot.addWidget(wizard)
    qtbot.waitUntil(lambda: wizard.feed.exhausted and not wizard.timer.isActive(), timeout=20000)
    text = wizard.status.text()
    assert "no compass readings" in text and text.count("End of the log") == 0
    wizard.tick()  # a late tick (a queued timer event) does not add to it
    assert wizard.status.text() == text and not wizard.save_button.isEnabled()
    wizard.close()


def test_compass_wizard_refuses_mixed_magnetic_states(qtbot, qt_warnings, tmp_path):
    from imuscope.app.wizards.compass_wizard import CompassWizard

    first = tumble_then_rotate(3)
    magnet = tumble_then_rotate(3)  # the same motion again with a magnet stuck on the board
    magnet.mag_gauss = magnet.mag_gauss + [0.0, 0.05, 0.2]
    magnet.time_s = magnet.time_s + first.time_s[-1] + 0.004
    wizard = CompassWizard(
        None, played(tmp_path, SampleBlock.concat([first, magnet])), serial="mixed"
    )
    qtbot.addWidget(wizard)
    wizard.timer.stop()
    wizard.process_all()
    assert not wizard.save()
    assert "mixed magnetic states" in wizard.status.text()
    assert load_profile("mixed")["compass"] is None
    wizard.close()


def test_compass_wizard_screenshot_mid_capture(qtbot, qt_warnings, tmp_path):
    """Renders with real OpenGL and checks the picture is not blank (the README's screenshot)."""
    from imuscope.app.wizards.compass_wizard import CompassWizard

    block = simulate("calibration-tumble", None, seed=3, errors=ERRORS).slice_time(0, 75)
    wizard = CompassWizard(None, played(tmp_path, block))
    qtbot.addWidget(wizard)
    wizard.timer.stop()
    wizard.show()
    qtbot.waitExposed(wizard)
    wizard.process_all()
    image = wizard.view.grabFramebuffer()
    assert image.width() > 300
    pixels = np.array(
        [
            [image.pixelColor(x, y).red() for x in range(0, image.width(), 7)]
            for y in range(0, image.height(), 7)
        ]
    )
    assert pixels.std() > 5  # sphere, dots and readings drawn over the dark background
    wizard.grab().save(str(tmp_path / "compass-wizard.png"))
    assert (tmp_path / "compass-wizard.png").stat().st_size > 10000
    wizard.close()


def test_gyro_wizard_still_capture_saved(qtbot, qt_warnings):
    from imuscope.app.wizards import open_gyro_wizard

    ring = SampleRing(250 * 30)
    wizard = open_gyro_wizard(None, ring, serial="301234", duration_s=5.0)
    qtbot.addWidget(wizard)
    wizard.start()
    wizard.timer.stop()
    rest = simulate("rest", 8.0, seed=5)
    for _ in feed_ring(ring, rest, 0.5):
        wizard.tick()
        if wizard.state != "capturing":
            break
    assert wizard.state == "done", wizard.status.text()
    assert wizard.progress.value() == 1000 and wizard.rate_gauge.value() < 50
    assert wizard.save()
    profile = load_profile("301234")
    assert len(profile["gyro_offsets_dps"]) == 3
    assert np.all(np.abs(np.array(profile["gyro_offsets_dps"])) < 0.1)


def test_gyro_wizard_refuses_when_moved_and_says_why(qtbot, qt_warnings, tmp_path):
    from imuscope.app.wizards import open_gyro_wizard
    from imuscope.core.session.log_playback import LogPlayback

    moving = simulate("rest", 3.0, seed=5)
    turn = simulate("rotate", 10.0, seed=5)
    turn.time_s = turn.time_s + moving.time_s[-1] + 0.004
    wizard = open_gyro_wizard(
        None,
        LogPlayback(log_file(tmp_path, SampleBlock.concat([moving, turn])), block_s=0.5),
        serial="moved",
        duration_s=10.0,
    )
    qtbot.addWidget(wizard)
    wizard.start()
    wizard.timer.stop()
    wizard.run_to_end()
    assert wizard.state == "refused"
    assert (
        "Refused — not still" in wizard.status.text() and "3." in wizard.status.text()
    )  # says when
    assert not wizard.save_button.isEnabled() and not wizard.save()
    assert load_profile("moved")["gyro_offsets_dps"] is None


def test_latency_wizard_to_saved_profile(qtbot, qt_warnings, tmp_path):
    from imuscope.app.wizards import open_latency_wizard

    block = simulate(
        "rotate", None, seed=8, errors=ErrorModel(compass_delay_ms=16.0)
    )  # 33 s: x, y, z
    wizard = open_latency_wizard(None, log_file(tmp_path, block), serial="301234", duration_s=20.0)
    qtbot.addWidget(wizard)
    wizard.start()
    wizard.timer.stop()
    wizard.run_to_end()
    assert wizard.state == "done", wizard.status.text()
    assert all(bar.value() == bar.maximum() for bar in wizard.axis_bars)
    assert abs(wizard.result.latency_samples - 4.0) <= 1.0 and wizard.lag_line.isVisible()
    x, y = wizard.curve.getData()
    assert len(x) == 41
    assert wizard.save()
    assert load_profile("301234")["compass_latency_ms"] == pytest.approx(wizard.result.latency_ms)


def test_latency_wizard_refuses_a_still_capture(qtbot, qt_warnings, tmp_path):
    from imuscope.app.wizards import open_latency_wizard

    wizard = open_latency_wizard(
        None, log_file(tmp_path, simulate("rest", 6.0, seed=1)), serial="still", duration_s=5.0
    )
    qtbot.addWidget(wizard)
    wizard.start()
    wizard.timer.stop()
    wizard.run_to_end()
    assert wizard.state == "refused" and "hardly turned" in wizard.status.text()
    assert not wizard.save()
    assert load_profile("still")["compass_latency_ms"] is None


def test_no_source_is_a_clear_error(qtbot):
    from imuscope.app.wizards import open_gyro_wizard

    with pytest.raises(ValueError, match="no data source"):
        open_gyro_wizard(None, None)


def test_compass_wizard_takes_the_expected_field_from_a_location(qtbot, qt_warnings, tmp_path):
    from imuscope.app.wizards.compass_wizard import CompassWizard
    from imuscope.core.calibration.world_field import total_field_gauss

    wizard = CompassWizard(None, played(tmp_path, simulate("rest", 2.0, seed=1)), serial="krakow")
    qtbot.addWidget(wizard)
    wizard.timer.stop()
    wizard.latitude_box.setValue(50.06)
    wizard.longitude_box.setValue(19.94)
    value = wizard.field_from_model()
    assert 0.45 < value < 0.53  # Kraków, the report's lab: about 0.50 G
    assert wizard.expected_box.value() == pytest.approx(round(total_field_gauss(50.06, 19.94), 4))
    assert wizard.capture.expected_field_gauss == pytest.approx(wizard.expected_box.value())
    wizard.close()


def test_accelerometer_wizard_lights_each_face_and_saves_the_offsets_and_gains(qtbot, qt_warnings):
    from imuscope.app.wizards import open_accelerometer_wizard

    errors = ErrorModel(accel_bias_g=(0.015, -0.01, 0.02), accel_gain=(1.012, 0.993, 1.006))
    ring = SampleRing(250 * 120)
    wizard = open_accelerometer_wizard(None, ring, serial="301234")
    qtbot.addWidget(wizard)
    wizard.start()
    wizard.timer.stop()
    faces = simulate("six-faces", None, seed=4, errors=errors)
    lit_after_the_rolls = None
    for _ in feed_ring(ring, faces, 0.5):
        wizard.tick()
        if lit_after_the_rolls is None and wizard.blocks and wizard.blocks[-1].time_s[-1] > 26.0:
            lit_after_the_rolls = [label.text().startswith("✔") for label in wizard.face_labels]
        if wizard.state != "capturing":
            break
    # level and the rolls light z and y; the nose up and down come later
    assert lit_after_the_rolls == [True, True, False, False, True, True]
    assert wizard.state == "done", wizard.status.text()
    assert all(label.text().startswith("✔") for label in wizard.face_labels)
    assert "Gains" in wizard.figures.text() and "more orientation" in wizard.figures.text()
    assert wizard.save()
    stored = load_profile("301234")["accelerometer"]
    np.testing.assert_allclose(stored["offset_g"], errors.accel_bias_g, atol=3e-4)
    np.testing.assert_allclose(stored["gain"], errors.accel_gain, atol=3e-4)


def test_accelerometer_wizard_on_a_log_held_on_one_face_says_what_is_missing(
    qtbot, qt_warnings, tmp_path
):
    from imuscope.app.wizards import open_accelerometer_wizard
    from imuscope.core.session.log_playback import LogPlayback

    wizard = open_accelerometer_wizard(
        None,
        LogPlayback(log_file(tmp_path, simulate("rest", 10.0, seed=2)), block_s=1.0),
        serial="flat",
    )
    qtbot.addWidget(wizard)
    wizard.start()
    wizard.timer.stop()
    wizard.run_to_end()
    assert wizard.state == "refused" and "before every face was held still" in wizard.status.text()
    assert [label.text().startswith("✔") for label in wizard.face_labels] == [True] + [False] * 5
    assert not wizard.save() and load_profile("flat")["accelerometer"] is None


def _shot(qtbot, wizard, path):
    """A picture of the whole dialog with its GL view (to look at), checked not blank."""
    wizard.show()
    qtbot.waitExposed(wizard)
    wizard.view.update()
    qtbot.wait(50)
    image = wizard.view.grabFramebuffer()
    pixels = np.array(
        [
            [image.pixelColor(x, y).red() for x in range(0, image.width(), 7)]
            for y in range(0, image.height(), 7)
        ]
    )
    assert pixels.std() > 5
    wizard.grab().save(str(path))
    assert path.stat().st_size > 10000


def test_compass_wizard_on_a_still_board_lights_one_dot_and_uses_no_fit(
    qtbot, qt_warnings, tmp_path
):
    from imuscope.app.wizards.compass_wizard import CompassWizard

    wizard = CompassWizard(
        None, played(tmp_path, simulate("rest", 20.0, seed=1)), serial="still-compass"
    )
    qtbot.addWidget(wizard)
    wizard.timer.stop()
    wizard.process_all()
    counts = wizard.capture.region_counts()
    assert np.count_nonzero(counts) == 1  # readings of a still board cover one region
    assert wizard.metric_labels["gaps_pct"].text().startswith("99")
    assert (
        wizard.metric_labels["variance_pct"].text() == "—"
    )  # no figure of a fit that is not the field
    assert not wizard.corrected_button.isEnabled() and wizard.raw_button.isChecked()
    assert "not the local field" in wizard.field_label.text()
    assert (
        wizard.gate_label.text().startswith("Keep turning") and not wizard.save_button.isEnabled()
    )
    _shot(qtbot, wizard, tmp_path / "compass-wizard-still.png")
    assert not wizard.save()
    text = wizard.status.text()
    assert (
        text.startswith("Refused:")
        and text.count("barely rotated") == 1
        and text.count("fitted field") == 1
    )
    assert "dip" not in text
    wizard.close()


def test_compass_wizard_partial_turns_offer_a_hard_iron_result_applied_without_saving(
    qtbot, qt_warnings, tmp_path
):
    from imuscope.app.wizards.compass_wizard import CompassWizard

    device = FakeDevice()
    no_soft_iron = ERRORS.with_(
        soft_iron=((1, 0, 0), (0, 1, 0), (0, 0, 1))
    )  # what an offset alone can get right
    block = simulate("calibration-tumble", None, seed=3, errors=no_soft_iron).slice_time(0, 30)
    wizard = CompassWizard(None, played(tmp_path, block), device=device, serial="half")
    qtbot.addWidget(wizard)
    wizard.timer.stop()
    wizard.process_all()
    assert wizard.capture.model == "hard-iron"
    assert wizard.gate_label.text().startswith("Offset only (hard iron)")
    assert wizard.stage_label.text() == "hard-iron: offset only (soft iron: identity)"
    assert wizard.apply_button.isEnabled()  # no Save needed first
    _shot(qtbot, wizard, tmp_path / "compass-wizard-hard-iron.png")
    assert wizard.apply_to_device(), wizard.status.text()
    assert device.params is not None and "not saved in the profile" in wizard.status.text()
    assert load_profile("half")["compass"] is None
    np.testing.assert_allclose(
        [device.params[f"offset{i}"] for i in range(3)], HARD_IRON, atol=0.002
    )
    assert wizard.save() and "hard-iron" in wizard.status.text()
    stored = load_profile("half")["compass"]
    assert stored["model"] == "hard-iron" and len(stored["offset_sigma_gauss"]) == 3
    wizard.close()


def test_compass_wizard_full_verdict_names_the_red_dots(qtbot, qt_warnings, tmp_path):
    """The verdict never says "save it" over red dots without saying how many stay red."""
    from imuscope.app.wizards.compass_wizard import CompassWizard, red_dots

    block = simulate("calibration-tumble", None, seed=3, errors=ERRORS).slice_time(0, 62)
    wizard = CompassWizard(None, played(tmp_path, block), serial="tumble")
    qtbot.addWidget(wizard)
    wizard.timer.stop()
    wizard.process_all()
    empty = red_dots(wizard.capture.region_counts())
    assert wizard.capture.model == "full" and empty > 0
    assert (
        wizard.gate_label.text() == f"Full calibration — save it ({empty} dots still red: optional)"
    )
    assert "a few may stay red" in wizard.findChildren(type(wizard.status))[0].text() or any(
        "a few may stay red" in label.text() for label in wizard.findChildren(type(wizard.status))
    )
    _shot(qtbot, wizard, tmp_path / "compass-wizard-full.png")
    assert wizard.save() and "full (hard and soft iron)" in wizard.status.text()
    assert load_profile("tumble")["compass"]["model"] == "full"
    wizard.close()


def test_gyro_wizard_on_the_moving_simulator_offers_to_put_it_at_rest(qtbot, qt_warnings, tmp_path):
    from imuscope.app.wizards import open_gyro_wizard
    from imuscope.core.devices import open_device

    device = open_device("sim://?scenario=mixed&seed=1")
    device.open()
    ring = SampleRing(250 * 30)
    wizard = open_gyro_wizard(None, ring, device=device, serial="sim-gyro", duration_s=5.0)
    qtbot.addWidget(wizard)
    assert (
        wizard.help_button.isVisibleTo(wizard) and "cannot be put down" in wizard.help_label.text()
    )

    def run_device(seconds):
        for _ in range(int(seconds / 0.02)):
            ring.on_block(device.read(0.1))
            wizard.tick()
            if wizard.state != "capturing":
                return

    wizard.start()  # as a user would first: the simulator moves within the 5 s
    wizard.timer.stop()
    run_device(8.0)
    assert (
        wizard.state == "refused"
        and "switch it to rest with the button above" in wizard.status.text()
    )
    assert wizard.help_button.isVisibleTo(wizard)
    wizard.show()
    qtbot.waitExposed(wizard)
    wizard.grab().save(str(tmp_path / "gyro-wizard-simulator.png"))
    wizard.help_button.click()
    wizard.timer.stop()
    assert device.scenario == "rest"
    run_device(8.0)
    assert wizard.state == "done", wizard.status.text()
    bias = device.info.calibration["simulator"]["errors"]["gyro_bias_dps"]
    assert (
        np.abs(np.array(wizard.result.offsets_dps) - bias).max() < 0.01
    )  # the simulator's own bias
    assert device.scenario == "mixed" and "back to “mixed”" in wizard.help_label.text()
    device.close()
    wizard.close()


def test_gyro_wizard_on_a_replay_says_where_it_is_still_and_uses_that_stretch(
    qtbot, qt_warnings, tmp_path
):
    from imuscope.app.wizards import open_gyro_wizard
    from imuscope.core.session.log_playback import LogPlayback

    log = simulate("mixed", None, seed=2)  # still for its first 3.5 s and its last 2.5 s
    wizard = open_gyro_wizard(
        None,
        LogPlayback(log_file(tmp_path, log), block_s=0.5),
        serial="replay-gyro",
        duration_s=10.0,
    )
    qtbot.addWidget(wizard)
    text = wizard.help_label.text()
    assert "holds still at 0.0–3.5 s" in text and "58.5–61.0 s" in text
    wizard.start()
    wizard.timer.stop()
    wizard.run_to_end()
    assert wizard.state == "refused" and "holds still at 0.0–3.5 s" in wizard.status.text()
    assert wizard.help_button.text() == "Use 0.0–3.5 s"
    wizard.show()
    qtbot.waitExposed(wizard)
    wizard.grab().save(str(tmp_path / "gyro-wizard-replay.png"))
    wizard.help_button.click()
    wizard.timer.stop()
    wizard.run_to_end()
    assert wizard.state == "done", wizard.status.text()
    assert "from 0.0 to 3.5 s" in wizard.status.text() and wizard.result.duration_s >= 2.9
    assert wizard.save() and load_profile("replay-gyro")["gyro_offsets_dps"] is not None
    wizard.close()


def test_a_wizard_fed_by_replay_gives_the_calibration_of_the_log_itself(
    qtbot, qt_warnings, tmp_path
):
    """A log played through replay:// as a device: the gyro wizard's offsets are those of the log's
    own samples over the capture (what the wizards' former in-memory player gave, and what
    ``imuscope calibrate`` computes from them), bit for bit — and the same samples fed through a
    live ring, 40 ms at a time, give them too."""
    from imuscope.app.wizards import open_gyro_wizard
    from imuscope.core.calibration.gyro import calibrate_gyro
    from imuscope.core.logs import open_log

    bias_dps = (0.4, -0.25, 0.1)
    path = log_file(
        tmp_path, simulate("rest", 14.0, seed=6, errors=ErrorModel(gyro_bias_dps=bias_dps))
    )
    samples = open_log(path).read_all()
    expected = calibrate_gyro(
        samples.slice_time(samples.time_s[0], samples.time_s[0] + 10.0 + 1e-9)
    )
    np.testing.assert_allclose(expected.offsets_dps, bias_dps, atol=0.02)

    replayed = open_gyro_wizard(None, path, serial="replayed", duration_s=10.0)
    qtbot.addWidget(replayed)
    assert replayed.feed.is_log and replayed.feed.playback.url.startswith("replay://")
    replayed.start()
    replayed.timer.stop()
    replayed.run_to_end()
    assert replayed.state == "done", replayed.status.text()
    np.testing.assert_array_equal(replayed.result.offsets_dps, expected.offsets_dps)

    ring = SampleRing(250 * 30)
    live = open_gyro_wizard(None, ring, serial="live", duration_s=10.0)
    qtbot.addWidget(live)
    live.start()
    live.timer.stop()
    for _ in feed_ring(ring, samples, 0.04):
        live.tick()
        if live.state != "capturing":
            break
    assert live.state == "done", live.status.text()
    np.testing.assert_array_equal(live.result.offsets_dps, expected.offsets_dps)
    replayed.close()
    live.close()


def test_the_compass_wizard_fed_by_replay_fits_what_the_live_ring_fits(
    qtbot, qt_warnings, tmp_path
):
    """The same tumble as a log played through replay:// and as a device's ring fed 2 s at a time
    (the pace of the wizards' former player): the same model and, within 1 mG, the same offset."""
    from imuscope.app.wizards.compass_wizard import CompassWizard
    from imuscope.app.wizards.feed import WizardFeed
    from imuscope.core.logs import open_log
    from imuscope.core.session.log_playback import LogPlayback

    path = log_file(tmp_path, tumble_then_rotate())
    replayed = CompassWizard(None, WizardFeed(LogPlayback(path)), serial="replayed")
    qtbot.addWidget(replayed)
    replayed.timer.stop()
    replayed.process_all()
    assert replayed.feed.exhausted and replayed.capture.readings_seen > 20000

    ring = SampleRing(250 * 60)
    live = CompassWizard(None, WizardFeed(ring), serial="live")
    qtbot.addWidget(live)
    live.timer.stop()
    for _ in feed_ring(ring, open_log(path).read_all(), 2.0):
        live.capture.add(live.feed.pull())
        live.capture.update()
    assert live.capture.readings_seen == replayed.capture.readings_seen
    assert replayed.capture.model == live.capture.model == "full"
    offsets = [np.asarray(w.capture.result().as_json()["offset_gauss"]) for w in (replayed, live)]
    assert np.abs(offsets[0] - offsets[1]).max() < 1e-3
    assert np.abs(offsets[0] - HARD_IRON).max() < 0.005
    replayed.close()
    live.close()
