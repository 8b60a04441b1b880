"""The numbers printed in Duleba & Opalka's Tables 1-6, typed in for side-by-side comparison.

Nothing in the package computes a result from these; they are only printed and compared.
"""

from __future__ import annotations

__all__ = ["STATS_ROWS", "TABLE1", "TABLE5", "TABLE6", "TABLES_234"]

#: Table 1: (additions, multiplications) per method and m = 2..6.
TABLE1: dict[str, dict[int, tuple[int, int]]] = {
    "pinv": {2: (1, 5), 3: (11, 30), 4: (73, 202), 5: (464, 1575), 6: (3218, 13701)},
    "transpose": {m: (0, 0) for m in range(2, 7)},
    "mlm": {2: (0, 2), 3: (0, 3), 4: (0, 4), 5: (0, 5), 6: (0, 6)},
    "approx1": {2: (2, 3), 3: (3, 6), 4: (4, 10), 5: (5, 15), 6: (6, 21)},
    "approx2": {2: (12, 15), 3: (33, 42), 4: (72, 90), 5: (135, 165), 6: (228, 273)},
}

#: The method rows of Tables 2-4: (label, method, alpha).
STATS_ROWS: tuple[tuple[str, str, str | None], ...] = (
    ("Jacobian transp.", "transpose", None),
    ("L–M modified", "mlm", None),
    *((f"1st approx. a{k}", "approx1", f"a{k}") for k in range(1, 6)),
    *((f"2nd approx. a{k}", "approx2", f"a{k}") for k in range(1, 6)),
)

# (e_max, e_mean, sigma, pct_over_90) per row of STATS_ROWS
_T2 = (
    (88.7, 36.7, 21.1, 0.0),
    (153.0, 24.9, 23.8, 2.1),
    (0.0, 0.0, 0.0, 0.0),
    (179.9, 53.2, 36.7, 14.1),
    (179.9, 38.8, 35.8, 9.3),
    (84.8, 16.9, 14.9, 0.0),
    (89.9, 8.2, 14.9, 0.0),
    (0.0, 0.0, 0.0, 0.0),
    (179.9, 80.0, 29.5, 2.9),
    (179.9, 55.3, 36.3, 14.5),
    (82.6, 10.9, 11.9, 0.0),
    (89.9, 8.2, 14.9, 0.0),
)
_T3 = (
    (84.5, 57.6, 15.1, 0.0),
    (159.4, 28.0, 33.7, 8.4),
    (79.2, 37.5, 15.2, 0.0),
    (179.9, 81.7, 26.9, 34.0),
    (179.9, 66.6, 29.3, 19.2),
    (79.2, 37.5, 15.2, 0.0),
    (89.9, 29.0, 18.3, 0.0),
    (76.3, 28.7, 14.2, 0.0),
    (179.9, 96.1, 18.1, 72.7),
    (179.9, 82.0, 26.8, 33.9),
    (76.3, 28.7, 14.2, 0.0),
    (89.9, 21.6, 16.3, 0.0),
)
_T4 = (
    (67.5, 44.5, 14.9, 0.0),
    (106.2, 32.0, 19.6, 0.3),
    (57.2, 32.2, 13.3, 0.0),
    (179.9, 67.0, 39.3, 2.7),
    (179.9, 29.2, 30.5, 6.1),
    (57.2, 32.2, 13.3, 0.0),
    (89.9, 18.2, 15.1, 0.0),
    (46.0, 20.5, 10.4, 0.0),
    (179.9, 86.0, 31.1, 45.1),
    (179.8, 33.0, 33.6, 8.1),
    (46.0, 20.5, 10.4, 0.0),
    (89.9, 15.2, 14.6, 0.0),
)
_KEYS = ("e_max", "e_mean", "sigma", "pct_over_90")

#: Tables 2 (planar3), 3 (scara), 4 (puma): label -> {e_max, e_mean, sigma, pct_over_90} [deg, %].
TABLES_234: dict[int, dict[str, dict[str, float]]] = {
    t: {row[0]: dict(zip(_KEYS, vals)) for row, vals in zip(STATS_ROWS, data)}
    for t, data in ((2, _T2), (3, _T3), (4, _T4))
}

#: Table 5: seconds for 10 000 matrices B, per method and m = 3..6 (Mathematica).
TABLE5: dict[str, dict[int, float]] = {
    "pinv": {3: 1.672, 4: 5.125, 5: 14.828, 6: 39.98},
    "transpose": {3: 0.0, 4: 0.0, 5: 0.0, 6: 0.0},
    "mlm": {3: 0.265, 4: 0.312, 5: 0.36, 6: 0.406},
    "approx1": {3: 0.344, 4: 0.422, 5: 0.515, 6: 0.609},
    "approx2": {3: 2.094, 4: 2.969, 5: 4.016, 6: 5.313},
}

#: Table 6: (iterations, seconds) per task and method.
TABLE6: dict[int, dict[str, tuple[int, float]]] = {
    1: {
        "pinv": (11372, 5.85),
        "transpose": (14323, 6.31),
        "mlm": (9371, 4.44),
        "approx1": (8982, 5.08),
        "approx2": (8845, 5.21),
    },
    2: {
        "pinv": (6955, 3.92),
        "transpose": (7693, 2.96),
        "mlm": (7043, 3.22),
        "approx1": (7379, 4.14),
        "approx2": (7324, 4.00),
    },
    3: {
        "pinv": (2298, 2.26),
        "transpose": (1759, 1.02),
        "mlm": (1773, 1.39),
        "approx1": (1809, 1.78),
        "approx2": (1870, 1.87),
    },
}
