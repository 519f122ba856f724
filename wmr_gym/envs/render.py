"""pygame drawing of a WMRTrack env: the robot, its reference, its trail and an overlay.

Imported only when a frame is first asked for, so an env without a render mode never imports pygame.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
import pygame  # noqa: E402

WINDOW_PX = 600
FOLLOW_VIEW_M = 2.0  # width of the view that follows the robot when the path does not fit
MAX_FIT_SPAN_M = 4.0  # paths wider than this are followed rather than fitted
CHASSIS_LENGTH_M, CHASSIS_WIDTH_M = 0.11, 0.075
WHEEL_WIDTH_M = 0.012
COLORS = {
    "background": (250, 250, 247),
    "grid_fine": (232, 232, 228),
    "grid_metre": (190, 190, 185),
    "reference": (120, 120, 120),
    "ghost": (205, 205, 205),
    "ghost_wheel": (170, 170, 170),
    "trail": (40, 110, 200),
    "chassis": (40, 110, 200),
    "wheel": (30, 30, 30),
    "heading": (230, 120, 20),
    "text": (20, 20, 20),
}


class Renderer:
    """Draws frames of one env; ``draw(...)`` returns an (H, W, 3) uint8 array or shows the window.

    The env hands it each frame's state (``draw``'s arguments) and keeps the trail itself, recorded at every step
    while a render mode is set, so a frame drawn now and then still shows the whole path since reset.
    """

    def __init__(self, render_mode: str, fps: int, params: Any) -> None:
        self.render_mode = render_mode
        self.fps = fps
        self.params = params
        self._path: np.ndarray | None = None
        pygame.font.init()
        self.font = pygame.font.SysFont("dejavusansmono,monospace", 14)
        self.window: Any = None  # a pygame Surface once the window is open
        self.clock: Any = None
        self.surface = pygame.Surface((WINDOW_PX, WINDOW_PX))
        self._background = None

    def _set_path(self, path: np.ndarray) -> None:
        """A new episode's reference path (its (x, y) rows): fit the view to it and redraw the background."""
        self._path = path
        self._fit_view(path)
        self._background = None if self.follow else self._draw_background()

    def _draw_background(self):
        """The grid, scale bar and reference path, drawn once when the view does not move."""
        background = pygame.Surface((WINDOW_PX, WINDOW_PX))
        background.fill(COLORS["background"])
        self._draw_grid(background)
        pygame.draw.lines(background, COLORS["reference"], False, [self.world_to_px(*p) for p in self._path], 2)
        return background

    def _fit_view(self, path: np.ndarray) -> None:
        low, high = path.min(axis=0), path.max(axis=0)
        span = float(np.max(high - low))
        self.follow = span > MAX_FIT_SPAN_M
        width = FOLLOW_VIEW_M if self.follow else max(span, 0.5) * 1.25 + 0.3
        self.ppm = WINDOW_PX / width
        self.center = (low + high) / 2.0

    def world_to_px(self, x: float, y: float) -> tuple[int, int]:
        """Pixel (column, row) of a world point (x right, y up on screen)."""
        cx, cy = self.center
        return (
            int(round(WINDOW_PX / 2 + (x - cx) * self.ppm)),
            int(round(WINDOW_PX / 2 - (y - cy) * self.ppm)),
        )

    def _robot_polygon(self, pose, forward: float, left: float, dx: float = 0.0, dy: float = 0.0):
        x, y, theta = pose
        c, s = math.cos(theta), math.sin(theta)
        corners = [
            (dx + forward, dy + left),
            (dx - forward, dy + left),
            (dx - forward, dy - left),
            (dx + forward, dy - left),
        ]
        return [self.world_to_px(x + c * px - s * py, y + s * px + c * py) for px, py in corners]

    def _draw_robot(self, surface, pose, chassis_color, wheel_color) -> None:
        r = self.params.wheel_radius_m
        half_track = self.params.wheel_separation_m / 2.0
        pygame.draw.polygon(
            surface, chassis_color, self._robot_polygon(pose, CHASSIS_LENGTH_M / 2, CHASSIS_WIDTH_M / 2, -0.02, 0.0)
        )
        for side in (+1.0, -1.0):
            pygame.draw.polygon(
                surface, wheel_color, self._robot_polygon(pose, r, WHEEL_WIDTH_M / 2, 0.0, side * half_track)
            )
        x, y, theta = pose
        tip = (x + 0.07 * math.cos(theta), y + 0.07 * math.sin(theta))
        pygame.draw.line(surface, COLORS["heading"], self.world_to_px(x, y), self.world_to_px(*tip), 3)

    def _draw_grid(self, surface) -> None:
        half = WINDOW_PX / (2 * self.ppm)
        cx, cy = self.center
        for step, color in ((0.1, COLORS["grid_fine"]), (1.0, COLORS["grid_metre"])):
            for gx in np.arange(math.floor((cx - half) / step) * step, cx + half + step, step):
                pygame.draw.line(surface, color, self.world_to_px(gx, cy - half), self.world_to_px(gx, cy + half))
            for gy in np.arange(math.floor((cy - half) / step) * step, cy + half + step, step):
                pygame.draw.line(surface, color, self.world_to_px(cx - half, gy), self.world_to_px(cx + half, gy))
        # scale bar: 0.1 m
        x0, y0 = 15, WINDOW_PX - 18
        pygame.draw.line(surface, COLORS["text"], (x0, y0), (x0 + int(0.1 * self.ppm), y0), 3)
        surface.blit(self.font.render("10 cm", True, COLORS["text"]), (x0, y0 - 18))

    def draw(self, time_s: float, pose, reference_pose, voltages, trail, path: np.ndarray):
        """One frame: the robot at ``pose`` and its reference at ``reference_pose`` (m, m, rad), the trail (list of
        (x, y) since reset), the episode's reference path ((M, 2) rows) and the voltages (right, left; V)."""
        if self._path is None or path is not self._path:
            self._set_path(path)
        if self.follow:
            self.center = np.array(pose[:2])
        surface = self.surface
        if self._background is not None:
            surface.blit(self._background, (0, 0))
        else:
            surface.blit(self._draw_background(), (0, 0))
        ref = reference_pose
        self._draw_robot(surface, ref[:3], COLORS["ghost"], COLORS["ghost_wheel"])  # the reference robot
        if len(trail) > 1:
            pygame.draw.lines(surface, COLORS["trail"], False, [self.world_to_px(*p) for p in trail], 2)
        self._draw_robot(surface, pose, COLORS["chassis"], COLORS["wheel"])
        dx, dy = ref[0] - pose[0], ref[1] - pose[1]
        heading_error = math.degrees((ref[2] - pose[2] + math.pi) % (2 * math.pi) - math.pi)
        u_right, u_left = voltages
        lines = [
            f"t = {time_s:5.2f} s",
            f"position error = {1000 * math.hypot(dx, dy):7.1f} mm",
            f"heading error  = {heading_error:7.2f} deg",
            f"voltage R/L = {u_right:+5.2f} / {u_left:+5.2f} V",
        ]
        for i, line in enumerate(lines):
            surface.blit(self.font.render(line, True, COLORS["text"]), (10, 8 + 17 * i))

        if self.render_mode == "human":
            if self.window is None:
                pygame.display.init()
                self.window = pygame.display.set_mode((WINDOW_PX, WINDOW_PX))
                pygame.display.set_caption("wmr-gym")
                self.clock = pygame.time.Clock()
            self.window.blit(surface, (0, 0))
            pygame.event.pump()
            pygame.display.flip()
            self.clock.tick(self.fps)
            return None
        return np.transpose(pygame.surfarray.array3d(surface), (1, 0, 2))

    def close(self) -> None:
        if self.window is not None:
            pygame.display.quit()
            self.window = None


def save_video(frames: list[np.ndarray], path: Path | str, fps: int, every: int = 1, shrink: int = 1) -> Path:
    """Write frames to .gif or .mp4 with imageio.

    ``every`` keeps one frame in that many (the frame rate is divided to match, so the video stays real-time);
    ``shrink`` keeps one pixel in that many along each axis (a smaller file).
    """
    import imageio.v2 as imageio

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    kept = [frame[::shrink, ::shrink] for frame in frames[::every]]
    if path.suffix.lower() == ".gif":
        imageio.mimsave(path, kept, duration=1000.0 * every / fps, loop=0)  # type: ignore[arg-type]  # imageio's stubs: a list of arrays is what it takes
    else:
        imageio.mimsave(path, kept, fps=fps / every)  # type: ignore[arg-type]  # imageio's stubs: a list of arrays is what it takes
    return path
