"""*Check robustness* end-to-end in a real Chromium (issue #14's Studio must-show).

The demo document (the 3 cm step) is checked on 6 perturbed models from the browser: the panel
shows the fall rate and each foot's landing p90, the numbers are the engine's (the same draw as
``gaitstudio simulate --robust 6``), and the floor carries a point per model and the p90 ellipse
beside each foot's drawn landing. The machine may be loaded: waits are generous.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from engine.robust import robust_measure
from studio.app import start_studio
from studio.panels.dynamics import DynamicsPanel
from tests.studio.test_browser import (
    CHROMIUM,
    LIGHTING,
    chromium_context,
    click,
    open_page,
    wait_until,
)
from tests.studio.test_browser_jobs import field, shot, status_text

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(not CHROMIUM.exists(), reason="/usr/bin/chromium missing (`make browser`)"),
]

MODELS = 6


@pytest.fixture(scope="module")
def studio(tmp_path_factory):
    st = start_studio(
        port=0, demo=True, data_dir=tmp_path_factory.mktemp("data"), lighting=LIGHTING
    )
    yield st
    st.stop()


@pytest.fixture(scope="module")
def page(tmp_path_factory, studio):
    for ctx in chromium_context(tmp_path_factory, height=1400):
        yield open_page(ctx, studio)


def test_check_robustness_shows_fall_rate_and_landing_spread(page, studio):
    view = studio.sidebar[DynamicsPanel].robustness
    box = field(page, "Robust models")
    box.fill(str(MODELS))
    box.press("Enter")
    wait_until(lambda: int(view.models.value) == MODELS, timeout_s=60, what="the model count")
    page.get_by_role("button", name="Check robustness", exact=True).scroll_into_view_if_needed()
    click(page, "Check robustness")
    page.get_by_text(
        re.compile(r"robustness \(drawn, 6 models\): fall rate \d+ %")
    ).first.wait_for()
    checked = view.channel.result
    report = checked.report
    doc = studio.session.document
    again = robust_measure(studio.robot, doc.drawn, n=MODELS, seed=0)  # what the CLI would draw
    assert report.chi.tolist() == again.chi.tolist() and report.fell.tolist() == again.fell.tolist()
    text = status_text(page)
    assert f"fall rate {100 * report.fall_rate:.0f} %" in text
    for side in ("left", "right"):
        p90 = report.to_dict()["feet"][side]["pos_mm_p90"]
        assert f"{side} foot landing p90 {p90:.2f} mm" in text
        cloud, ellipse = view._points[side], view._ellipses[side]  # noqa: SLF001 - the scene
        wait_until(lambda c=cloud: c.visible and len(c.points) == MODELS, what="landing points")
        np.testing.assert_allclose(cloud.points[:, :2], report.feet[side].landings, atol=1e-3)
        centre = np.asarray(ellipse.points)[:, 0, :2].mean(axis=0)
        assert np.allclose(centre, report.feet[side].ellipse[0], atol=1e-3) and ellipse.visible
        drawn = np.asarray(view._drawn[side].position)[:2]  # noqa: SLF001
        np.testing.assert_allclose(drawn, report.feet[side].reference)
    shot(page, "studio-robustness.png")
