"""The annotation tool in a real browser: Debian's chromium, headless, driven by Playwright.

Annotates one scene of the sample recording end to end (log in, describe, take the
parser's proposal, click an object off the grounding, confirm) and checks that the saved
row round-trips through Parquet. Skips when chromium or playwright is missing
(``scripts/setup.sh`` installs both).
"""

from __future__ import annotations

import os
import shutil
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest

from annotate.dataset import read_dataset, read_jsonl, write_dataset
from annotate.dataset_v2 import Status
from annotate.server import make_server

CHROMIUM = "/usr/bin/chromium"
LF = "lambda x. exists y. drink(x) & left_rel(x, y) & food(y)"

pytestmark = pytest.mark.skipif(not os.access(CHROMIUM, os.X_OK) or shutil.which(CHROMIUM)
                                is None, reason=f"{CHROMIUM} is not installed")


@pytest.fixture
def one_scene_server(table1_ds: Path) -> Iterator[tuple[str, Path]]:
    srv = make_server(table1_ds, "127.0.0.1", 0)
    thread = threading.Thread(target=srv.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{srv.server_port}", table1_ds
    finally:
        srv.shutdown()
        srv.server_close()
        thread.join(5)


def _screenshot(page: object, path: Path) -> None:
    """A PNG of the page in 256 colours (a quarter of the bytes, for docs/)."""
    import io

    from PIL import Image

    data = page.screenshot()  # type: ignore[attr-defined]
    image = Image.open(io.BytesIO(data)).convert("RGB")
    image.quantize(colors=256, method=Image.Quantize.MEDIANCUT).save(path, optimize=True)


@pytest.mark.slow  # about 3 s idle: chromium starts, one scene annotated
def test_annotate_a_scene_end_to_end(one_scene_server: tuple[str, Path], tmp_path: Path,
                                     request: pytest.FixtureRequest) -> None:
    sync_api = pytest.importorskip("playwright.sync_api")
    url, folder = one_scene_server
    shots = os.environ.get("KEJIA_SCREENSHOTS")  # docs: KEJIA_SCREENSHOTS=docs pytest ...
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        try:
            page = browser.new_page(viewport={"width": 1400, "height": 900})
            page.goto(url)
            page.fill("#annotator", "alice")
            page.click("#start")
            page.wait_for_selector("#overlay rect")
            assert page.locator("#overlay rect").count() == 8
            assert page.locator("#kb tbody tr").count() == 8
            assert "0/3 scenes" in page.inner_text("#progress")
            page.fill("#sentence", "the drink to the left of a food")
            page.press("#sentence", "Enter")  # the parser proposes
            page.wait_for_function(f"document.getElementById('lf').value === '{LF}'")
            assert page.locator("#overlay rect.selected").count() == 2  # amsa 1 and water 6
            if shots:
                _screenshot(page, Path(shots) / "annotate-proposal.png")
            # the annotator disagrees on object 6: clicks its row off the grounding
            page.click("#kb-6")
            assert page.locator("#overlay rect.selected").count() == 1
            page.click("#box-8")  # clicking an object on the image puts it in
            assert page.locator("#box-8.selected").count() == 1
            page.click("#box-8")
            assert page.locator("#box-8.selected").count() == 0
            # a typed LF is checked as typed
            page.fill("#lf", "lambda x. drink(x")
            page.wait_for_selector("#lf.bad")
            assert "expected ')'" in page.inner_text("#lf-status")
            page.fill("#lf", LF)
            page.wait_for_selector("#lf.good")
            assert page.locator("#overlay rect.selected").count() == 2  # the LF's grounding
            page.keyboard.press("Escape")  # leave the field; digits toggle objects
            page.keyboard.press("6")
            assert page.locator("#overlay rect.selected").count() == 1
            page.keyboard.press("Control+Enter")  # confirm & next
            page.wait_for_function("document.getElementById('progress').textContent"
                                   ".includes('1/3 scenes')")
            page.wait_for_function("document.getElementById('scene-info').textContent"
                                   ".includes('table1-0001')")  # moved on
            if shots:
                page.goto(url)
                page.wait_for_selector("#overlay rect")
                page.fill("#sentence", "the can under the ice tea")
                page.press("#sentence", "Enter")
                page.wait_for_selector("#lf.good")
                _screenshot(page, Path(shots) / "annotate-tool.png")
        finally:
            browser.close()
    saved = read_jsonl(folder / "descriptions" / "alice.jsonl")
    assert len(saved) == 1
    row = saved[0]
    assert (row.scene_id, row.sentence, row.lf, row.grounding, row.status, row.annotator) == (
        "table1-0000", "the drink to the left of a food", LF, (1,), Status.CONFIRMED,
        "human:alice")
    assert row.proposal_lf == LF and row.proposal_grounding == (1, 6)
    assert row.time is not None and row.time.endswith("Z")
    path = tmp_path / "saved.parquet"
    write_dataset(path, saved)
    assert read_dataset(path) == saved
