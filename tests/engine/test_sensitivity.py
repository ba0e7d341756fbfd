"""The sensitivity table: on the drawn 3 cm step, gear play and one-point soles do what #13 says."""

from __future__ import annotations

from engine.calibrate.sensitivity import markdown, sensitivity
from engine.gaits import forward_step


def test_backlash_and_point_contact_worsen_the_drawn_step():
    rows = sensitivity(
        [(), ("servo.backlash_deg=1.0",), ("foot.contact=point",)],
        lambda r: forward_step(r, 0.03, "left"),
    )
    table, play, point = rows
    assert table.model_id == "khr1-21" and not table.fell
    assert table.landing_error_mm < 2.0 and abs(table.left_turn_deg) < 1.0
    assert play.chi > 1.5 * table.chi and play.landing_error_mm > 2 * table.landing_error_mm
    assert abs(point.left_turn_deg) > 2.0 > abs(table.left_turn_deg)  # one point per sole: turns
    text = markdown(rows, "t")
    assert "| servo.backlash_deg=1.0 |" in text and "(the table)" in text
