"""A report as Markdown and the same page as HTML (Python-Markdown with its tables extension), both beside
the pictures they show, so `report.md` reads on a code host and `report.html` in a browser."""

from __future__ import annotations

import html
import shutil
import subprocess
import tempfile
from pathlib import Path

import markdown

from cleannav.files import atomic_write_bytes

STYLE = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; max-width: 1180px; margin: 2em auto;
       padding: 0 1.5em; color: #1d1d1f; line-height: 1.5; }
h1 { font-size: 1.7em; margin-bottom: 0.2em; } h2 { margin-top: 1.6em; border-bottom: 1px solid #ddd; }
table { border-collapse: collapse; font-size: 0.88em; margin: 0.8em 0; }
th, td { border: 1px solid #d0d0d0; padding: 0.3em 0.6em; text-align: right; }
th { background: #f3f4f6; } td:nth-child(2), th:nth-child(2) { text-align: left; }
tbody tr:nth-child(odd) { background: #fafafa; }
img { max-width: 100%; margin: 0.3em 0.3em 0.3em 0; vertical-align: top; border: 1px solid #eee; }
p img { width: 31%; min-width: 240px; }
p img.wide, img[alt~="chart"], img[alt~="video"], img[alt~="grid"] { width: auto; }
code { background: #f3f4f6; padding: 0.1em 0.3em; border-radius: 3px; }
"""


def write_report(out: Path, text: str, title: str) -> tuple[Path, Path]:
    """Write `out/report.md` (`text`) and `out/report.html` (the same, rendered), atomically."""
    md = atomic_write_bytes(out / "report.md", text.encode())
    body = markdown.markdown(text, extensions=["tables"])
    page = (
        f'<!doctype html>\n<html lang="en"><head><meta charset="utf-8">'
        f'<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{html.escape(title)}</title><style>{STYLE}</style></head>\n<body>\n{body}\n</body></html>\n"
    )
    return md, atomic_write_bytes(out / "report.html", page.encode())


CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
)
"""Headless Chromium without its background connections (refused on a machine with no network)."""


def screenshot(page: Path, png: Path, size: tuple[int, int] = (1280, 2400), browser: str = "chromium") -> Path:
    """A screenshot of an HTML page as a real browser (headless Chromium, Debian's `chromium`) draws it."""
    if shutil.which(browser) is None:
        raise FileNotFoundError(f"{browser}: not installed (Debian: apt-get install chromium)")
    png.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run(
            [
                browser,
                *CHROMIUM_FLAGS,
                f"--user-data-dir={profile}",
                f"--window-size={size[0]},{size[1]}",
                f"--screenshot={png.resolve()}",
                page.resolve().as_uri(),
            ],
            check=True,
            capture_output=True,
            timeout=120,
        )
    return png
