"""Small SVG charts without a plotting library: a plot frame mapping data to pixels, and the document.

Used by ``flightloop cueing compare --report`` (time histories) and ``flightloop hq --plot`` (criterion
charts). A :class:`Frame` is a rectangle on the page with the data limits of each axis (linear or
log10); its methods return SVG elements as strings, which :func:`document` wraps into one SVG file.
"""

from __future__ import annotations

from dataclasses import dataclass
from html import escape

import numpy as np

COLOURS = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e")


@dataclass(frozen=True)
class Frame:
    """A plot area: top-left (x0, y0), size (pixels) and data limits (low, high) of each axis."""

    x0: float
    y0: float
    width: float
    height: float
    x_limits: tuple[float, float]
    y_limits: tuple[float, float]
    x_log: bool = False
    y_log: bool = False

    def __post_init__(self) -> None:
        for name, (low, high), log in (("x", self.x_limits, self.x_log), ("y", self.y_limits, self.y_log)):
            if not (np.isfinite(low) and np.isfinite(high)) or (log and low <= 0):
                raise ValueError(f"plot frame: {name} limits {low}, {high} are not plottable")

    @staticmethod
    def _fraction(v: np.ndarray, limits: tuple[float, float], log: bool) -> np.ndarray:
        low, high = limits
        if log:
            v, low, high = np.log10(v), np.log10(low), np.log10(high)
        return (v - low) / max(high - low, 1e-12)

    def px(self, x: np.ndarray | float) -> np.ndarray:
        """Pixel x of data x."""
        return self.x0 + self.width * self._fraction(np.asarray(x, dtype=float), self.x_limits, self.x_log)

    def py(self, y: np.ndarray | float) -> np.ndarray:
        """Pixel y of data y (up is larger)."""
        return self.y0 + self.height * (
            1.0 - self._fraction(np.asarray(y, dtype=float), self.y_limits, self.y_log)
        )

    def polyline(self, x: np.ndarray, y: np.ndarray, style: str, max_points: int = 800) -> str:
        """A polyline through (x, y), thinned to about ``max_points``, clipped to the frame by its limits."""
        step = max(1, len(x) // max_points)
        xs, ys = np.clip(self.px(x[::step]), self.x0, self.x0 + self.width), self.py(y[::step])
        ys = np.clip(ys, self.y0, self.y0 + self.height)
        points = " ".join(f"{a:.1f},{b:.1f}" for a, b in zip(xs, ys, strict=True))
        return f'<polyline fill="none" {style} points="{points}"/>'

    def border(self) -> str:
        """The frame's rectangle."""
        return (
            f'<rect x="{self.x0}" y="{self.y0}" width="{self.width}" height="{self.height}" fill="none" '
            'stroke="#ccc"/>'
        )

    def axes(self, x_ticks: list[float], y_ticks: list[float], x_label: str, y_label: str) -> list[str]:
        """Border, grid lines at the ticks with their values, and the axis labels."""
        parts = [self.border()]
        bottom, right = self.y0 + self.height, self.x0 + self.width
        for t in x_ticks:
            x = float(self.px(t))
            parts.append(f'<line x1="{x:.1f}" y1="{self.y0}" x2="{x:.1f}" y2="{bottom}" stroke="#eee"/>')
            parts.append(f'<text x="{x:.1f}" y="{bottom + 14}" text-anchor="middle">{t:g}</text>')
        for t in y_ticks:
            y = float(self.py(t))
            parts.append(f'<line x1="{self.x0}" y1="{y:.1f}" x2="{right}" y2="{y:.1f}" stroke="#eee"/>')
            parts.append(f'<text x="{self.x0 - 4}" y="{y + 4:.1f}" text-anchor="end">{t:g}</text>')
        middle = self.x0 + self.width / 2
        parts.append(f'<text x="{middle}" y="{bottom + 32}" text-anchor="middle">{escape(x_label)}</text>')
        cx, cy = self.x0 - 42, self.y0 + self.height / 2
        parts.append(
            f'<text x="{cx}" y="{cy}" text-anchor="middle" transform="rotate(-90 {cx} {cy})">'
            f"{escape(y_label)}</text>"
        )
        return parts

    def point(self, x: float, y: float, label: str, colour: str = COLOURS[0]) -> list[str]:
        """A marked point with its label; the point carries ``class="point"`` and its data coordinates."""
        px = float(np.clip(self.px(x), self.x0, self.x0 + self.width))
        py = float(np.clip(self.py(y), self.y0, self.y0 + self.height))
        return [
            f'<circle class="point" cx="{px:.1f}" cy="{py:.1f}" r="5" fill="{colour}" '
            f'data-x="{x:.6g}" data-y="{y:.6g}"><title>{escape(label)}</title></circle>',
            f'<text x="{px + 8:.1f}" y="{py - 6:.1f}" fill="{colour}">{escape(label)}</text>',
        ]

    def label(self, x: float, y: float, text: str, colour: str = "#555", anchor: str = "start") -> str:
        """Text at data (x, y); ``anchor``: SVG's text-anchor (start: the text begins there, end: ends)."""
        px, py = float(self.px(x)), float(self.py(y))
        return f'<text x="{px:.1f}" y="{py:.1f}" fill="{colour}" text-anchor="{anchor}">{escape(text)}</text>'


def document(width: int, height: int, parts: list[str], title: str | None = None) -> str:
    """An SVG document of ``parts`` (12 px sans-serif), with an optional title at the top left."""
    head = (
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
        'font-family="sans-serif" font-size="12">'
    )
    top = [f'<text x="10" y="20" font-size="14">{escape(title)}</text>'] if title else []
    return "\n".join([head, '<rect width="100%" height="100%" fill="white"/>', *top, *parts, "</svg>"])
