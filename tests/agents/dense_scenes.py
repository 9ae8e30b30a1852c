"""Dense scenes as ``random_scenario`` drew them before its start rule also asked for the safe set of
the safety rule (both vehicles braking at the bound): the scenes the safety tests were written on.

``(1002, 2, 12)``: before the safety rule the cautious V9 accelerated at +3 into V10 (1.6 s).
``(1011, 3, 12)``: the host, closing on a braking cautious V4, switched to +2 at 0.6 s.
``(1032, 3, 25)``, ``(1285, 4, 29)``: the field pushed a lane-keeping host into a car alongside.
"""

from stackelberg_env.scenarios import Scenario, VehicleSpec


def _scene(name, n_lanes, rows):
    vehicles = tuple(VehicleSpec(n, lane, x, v, style=s) for n, lane, x, v, s in rows)
    return Scenario(name, n_lanes, vehicles, duration_s=20.0, min_headway=2.0)


SCENES = {
    (1002, 2, 12): _scene(
        "random_1002", 2, [
            ("HV", 2, 0.0, 16.14, "normal"),
            ("V1", 1, 121.86, 12.67, "cautious"),
            ("V2", 1, 69.82, 10.25, "cautious"),
            ("V3", 1, 146.89, 12.83, "normal"),
            ("V4", 2, 13.94, 12.39, "normal"),
            ("V5", 1, -38.31, 11.03, "aggressive"),
            ("V6", 1, 80.5, 8.29, "aggressive"),
            ("V7", 2, -43.89, 10.54, "aggressive"),
            ("V8", 1, 170.25, 10.96, "cautious"),
            ("V9", 1, 1.45, 16.97, "cautious"),
            ("V10", 1, 13.79, 14.76, "normal"),
            ("V11", 1, 154.3, 16.12, "cautious"),
        ],
    ),
    (1011, 3, 12): _scene(
        "random_1011", 3, [
            ("HV", 1, 0.0, 17.38, "normal"),
            ("V1", 1, -28.98, 8.98, "aggressive"),
            ("V2", 1, 15.44, 13.03, "normal"),
            ("V3", 3, 156.83, 14.2, "aggressive"),
            ("V4", 1, 8.5, 13.87, "cautious"),
            ("V5", 3, -79.47, 18.16, "normal"),
            ("V6", 1, -43.19, 14.09, "cautious"),
            ("V7", 2, -77.21, 16.78, "normal"),
            ("V8", 1, 67.13, 12.54, "aggressive"),
            ("V9", 2, -66.6, 13.72, "aggressive"),
            ("V10", 3, -41.11, 12.06, "aggressive"),
            ("V11", 1, 26.32, 9.27, "aggressive"),
        ],
    ),
    (1032, 3, 25): _scene(
        "random_1032", 3, [
            ("HV", 2, 0.0, 15.41, "normal"),
            ("V1", 3, 293.68, 16.56, "aggressive"),
            ("V2", 2, 54.91, 8.41, "cautious"),
            ("V3", 1, 198.88, 16.74, "aggressive"),
            ("V4", 2, 94.27, 8.56, "aggressive"),
            ("V5", 2, 275.3, 14.22, "aggressive"),
            ("V6", 2, 194.49, 9.07, "normal"),
            ("V7", 3, -48.56, 18.9, "cautious"),
            ("V8", 3, 161.0, 10.59, "normal"),
            ("V9", 1, -12.0, 19.4, "cautious"),
            ("V10", 3, 191.89, 17.61, "normal"),
            ("V11", 1, -32.49, 19.2, "normal"),
            ("V12", 1, 237.16, 13.77, "normal"),
            ("V13", 1, 140.04, 11.6, "cautious"),
            ("V14", 3, 253.3, 19.67, "normal"),
            ("V15", 2, 182.59, 15.17, "normal"),
            ("V16", 2, -26.48, 16.18, "aggressive"),
            ("V17", 3, 172.61, 18.34, "normal"),
            ("V18", 3, 1.13, 9.5, "aggressive"),
            ("V19", 2, 12.42, 8.88, "cautious"),
            ("V20", 3, 134.27, 19.43, "normal"),
            ("V21", 1, 263.19, 11.32, "cautious"),
            ("V22", 1, 284.44, 9.09, "cautious"),
            ("V23", 2, 168.81, 17.71, "aggressive"),
            ("V24", 2, -15.71, 15.17, "aggressive"),
        ],
    ),
    (1285, 4, 29): _scene(
        "random_1285", 4, [
            ("HV", 1, 0.0, 17.07, "normal"),
            ("V1", 2, -51.01, 8.65, "normal"),
            ("V2", 3, -73.95, 11.97, "aggressive"),
            ("V3", 1, -32.03, 11.82, "aggressive"),
            ("V4", 3, 135.99, 17.09, "cautious"),
            ("V5", 3, -52.22, 11.55, "normal"),
            ("V6", 3, 181.61, 8.05, "aggressive"),
            ("V7", 1, 69.65, 9.77, "cautious"),
            ("V8", 4, 108.77, 18.9, "normal"),
            ("V9", 2, 202.58, 8.98, "cautious"),
            ("V10", 2, -41.62, 11.69, "normal"),
            ("V11", 4, 22.96, 19.55, "aggressive"),
            ("V12", 4, 241.69, 11.66, "cautious"),
            ("V13", 4, 2.66, 11.64, "normal"),
            ("V14", 3, 56.53, 9.48, "normal"),
            ("V15", 4, -79.81, 12.01, "aggressive"),
            ("V16", 4, 38.19, 18.96, "aggressive"),
            ("V17", 1, 83.3, 17.94, "aggressive"),
            ("V18", 3, 110.3, 14.56, "aggressive"),
            ("V19", 2, 66.59, 11.74, "normal"),
            ("V20", 1, 228.61, 12.02, "cautious"),
            ("V21", 2, 32.76, 16.48, "normal"),
            ("V22", 1, -17.06, 8.56, "aggressive"),
            ("V23", 4, 92.56, 10.14, "normal"),
            ("V24", 2, 103.14, 12.87, "cautious"),
            ("V25", 2, 7.34, 14.33, "cautious"),
            ("V26", 4, 121.4, 19.12, "cautious"),
            ("V27", 1, -10.01, 19.8, "aggressive"),
            ("V28", 2, 174.67, 11.76, "aggressive"),
        ],
    ),
}
