//! The paper's own figures (Tables I-IV of "Learning from planned data"), for the report to set
//! ours beside. (P, R, F1) triples are percentages.

/// Table I, per candidate-set size: (size, [R, A, J^R, J^O] for S_G, S_M and N, then T of A and
/// of J, which the paper times once for both J variants).
pub struct Table1Column {
    /// Size of the grasp-candidate set.
    pub candidates: usize,
    /// First pick truly shared, percent, for R, A, J^R and J^O.
    pub s_g: [f64; 4],
    /// Mean time of A to its answer, ms.
    pub t_a: f64,
    /// Mean time of J to its answer, ms (both variants).
    pub t_j: f64,
    /// Tasks planned within the attempt limit, percent, for R, A, J^R and J^O.
    pub s_m: [f64; 4],
    /// Mean grasps tried until a plan, for R, A, J^R and J^O.
    pub n: [f64; 4],
}

/// Table I's three columns: 57, 109 and 352 candidates.
pub const TABLE1: [Table1Column; 3] = [
    Table1Column {
        candidates: 57,
        s_g: [9.5, 100.0, 86.6, 92.7],
        t_a: 5.7,
        t_j: 1.7,
        s_m: [6.1, 68.8, 63.9, 69.9],
        n: [23.6, 8.5, 12.0, 18.2],
    },
    Table1Column {
        candidates: 109,
        s_g: [7.0, 100.0, 87.4, 88.4],
        t_a: 11.0,
        t_j: 3.1,
        s_m: [5.3, 61.8, 63.2, 67.1],
        n: [27.0, 14.9, 15.5, 19.1],
    },
    Table1Column {
        candidates: 352,
        s_g: [6.2, 100.0, 81.1, 89.9],
        t_a: 34.1,
        t_j: 9.2,
        s_m: [4.2, 58.1, 59.3, 66.0],
        n: [26.5, 12.5, 12.6, 20.1],
    },
];

/// Precision, recall and F1, percent.
pub type Prf = (f64, f64, f64);

/// Table II: J, D, L, F at 100, 50, 15 and 5 % of the training data.
pub const TABLE2_FRACTIONS: [f64; 4] = [1.0, 0.5, 0.15, 0.05];
/// Table II's rows: per predictor (J, D, L, F), the scores at each of [`TABLE2_FRACTIONS`].
pub const TABLE2: [(&str, [Prf; 4]); 4] = [
    (
        "J",
        [
            (94.0, 95.3, 94.6),
            (94.2, 91.3, 93.0),
            (90.0, 81.9, 85.7),
            (85.9, 77.8, 81.6),
        ],
    ),
    (
        "D",
        [
            (92.9, 95.2, 94.1),
            (91.2, 94.4, 92.8),
            (78.9, 81.5, 80.2),
            (70.1, 80.4, 74.9),
        ],
    ),
    (
        "L",
        [
            (90.7, 97.3, 93.8),
            (89.7, 96.5, 93.0),
            (78.5, 93.2, 85.2),
            (77.4, 88.5, 82.6),
        ],
    ),
    (
        "F",
        [
            (98.2, 98.7, 98.4),
            (98.0, 98.4, 98.2),
            (94.5, 96.6, 95.5),
            (92.1, 94.0, 93.0),
        ],
    ),
];

/// Table III: models trained on 57, 83, 109 and 352 candidates, scored on 922.
pub const TABLE3_SETS: [usize; 4] = [57, 83, 109, 352];
/// Table III's rows: per predictor (J, D, L, F), the scores for each of [`TABLE3_SETS`].
pub const TABLE3: [(&str, [Prf; 4]); 4] = [
    (
        "J",
        [
            (72.7, 62.7, 67.3),
            (76.8, 45.5, 57.2),
            (81.1, 71.2, 75.8),
            (89.2, 86.3, 87.8),
        ],
    ),
    (
        "D",
        [
            (65.1, 45.5, 53.6),
            (67.9, 39.5, 50.0),
            (72.8, 54.6, 62.4),
            (76.2, 66.1, 70.7),
        ],
    ),
    (
        "L",
        [
            (65.5, 62.6, 64.0),
            (74.8, 45.1, 56.3),
            (76.3, 67.7, 71.7),
            (81.0, 74.2, 77.4),
        ],
    ),
    (
        "F",
        [
            (97.1, 98.3, 97.7),
            (97.9, 98.2, 98.1),
            (97.7, 98.3, 98.1),
            (97.8, 98.3, 98.2),
        ],
    ),
];

/// Table IV: per method, per training combination, the scores on the bunny, the mug and the
/// drill.
pub const TABLE4_OBJECTS: [&str; 3] = ["Bn", "Mg", "Pd"];
/// The training sets, rows of Table IV: the bottle (Bt) alone and with the others.
pub const TABLE4_COMBOS: [&str; 7] = [
    "Bt", "Bt+Bn", "Bt+Mg", "Bt+Pd", "Bt+Bn+Mg", "Bt+Mg+Pd", "Bt+Bn+Pd",
];
/// Table IV's blocks: per predictor (J, D, L), per combination of [`TABLE4_COMBOS`], the scores
/// on each of [`TABLE4_OBJECTS`].
pub const TABLE4: [(&str, [[Prf; 3]; 7]); 3] = [
    (
        "J",
        [
            [(1.6, 100.0, 3.2), (53.3, 62.1, 57.3), (23.6, 91.9, 37.6)],
            [(88.2, 97.9, 92.8), (63.0, 50.3, 55.9), (26.9, 16.8, 20.7)],
            [(1.7, 80.5, 3.4), (80.0, 97.7, 86.7), (20.8, 87.7, 33.7)],
            [(1.6, 98.8, 3.1), (32.9, 98.8, 49.4), (75.7, 95.8, 84.6)],
            [(80.6, 98.8, 88.8), (76.6, 96.6, 85.5), (29.6, 47.4, 36.4)],
            [(1.8, 89.1, 3.4), (74.8, 97.5, 84.7), (73.9, 96.2, 83.6)],
            [(85.8, 97.2, 91.1), (47.1, 54.5, 50.5), (74.2, 95.1, 83.4)],
        ],
    ),
    (
        "D",
        [
            [(4.2, 0.5, 0.1), (14.7, 6.7, 9.2), (21.5, 69.0, 32.8)],
            [(82.1, 55.2, 66.0), (75.0, 4.2, 7.9), (0.0, 0.0, 0.0)],
            [(0.0, 0.0, 0.0), (78.6, 85.7, 82.0), (0.0, 0.0, 0.0)],
            [(6.5, 2.1, 3.2), (47.4, 0.9, 1.7), (74.2, 75.8, 75.0)],
            [(80.6, 42.0, 55.2), (76.0, 82.8, 79.3), (0.0, 0.0, 0.0)],
            [(0.0, 0.0, 0.0), (76.1, 81.9, 78.9), (71.6, 70.1, 70.8)],
            [(85.3, 52.7, 65.1), (36.9, 0.8, 1.6), (71.3, 73.9, 72.5)],
        ],
    ),
    (
        "L",
        [
            [(6.2, 7.6, 6.8), (84.4, 39.6, 53.9), (45.5, 17.7, 25.5)],
            [(91.6, 81.6, 86.3), (88.6, 17.4, 29.1), (0.0, 0.0, 0.0)],
            [(5.6, 0.6, 1.2), (80.6, 92.3, 86.0), (0.0, 0.0, 0.0)],
            [(2.1, 0.3, 0.5), (87.8, 10.1, 18.1), (78.8, 88.8, 83.5)],
            [(88.9, 72.0, 79.5), (79.6, 91.7, 85.2), (0.0, 0.0, 0.0)],
            [(0.8, 0.3, 0.5), (79.2, 90.4, 84.4), (77.5, 85.5, 81.3)],
            [(90.3, 76.6, 82.9), (72.7, 6.7, 12.3), (78.0, 87.6, 82.6)],
        ],
    ),
];
