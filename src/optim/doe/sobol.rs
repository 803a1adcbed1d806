//! The Sobol' low-discrepancy sequence (Sobol' 1967) in Gray-code order (Antonov & Saleev
//! 1979) with the direction numbers of Joe & Kuo (2008), optionally with a random digital
//! shift: the [`Sobol`] sampler and its embedded direction numbers.

use rand::Rng;

use super::{check_levels, Batches, Design};
use crate::optim::types::{rng_from, OptimError, Point, Space};

/// Number of dimensions of the embedded Sobol' direction numbers.
pub const SOBOL_MAX_DIMENSIONS: usize = JOE_KUO.len() + 1;

const STREAM_SOBOL: u64 = 0x534f_424c;

/// Direction numbers of dimensions 2..=40 from Joe & Kuo (2008), file
/// `new-joe-kuo-6.21201`: (degree s of the primitive polynomial, its inner coefficients a,
/// initial direction numbers m₁..m_s). Dimension 1 (van der Corput) has none.
///
/// Copyright (c) 2008, Frances Y. Kuo and Stephen Joe, BSD licence; see
/// <https://web.maths.unsw.edu.au/~fkuo/sobol/>.
const JOE_KUO: [(u32, u32, &[u32]); 39] = [
    (1, 0, &[1]),
    (2, 1, &[1, 3]),
    (3, 1, &[1, 3, 1]),
    (3, 2, &[1, 1, 1]),
    (4, 1, &[1, 1, 3, 3]),
    (4, 4, &[1, 3, 5, 13]),
    (5, 2, &[1, 1, 5, 5, 17]),
    (5, 4, &[1, 1, 5, 5, 5]),
    (5, 7, &[1, 1, 7, 11, 19]),
    (5, 11, &[1, 1, 5, 1, 1]),
    (5, 13, &[1, 1, 1, 3, 11]),
    (5, 14, &[1, 3, 5, 5, 31]),
    (6, 1, &[1, 3, 3, 9, 7, 49]),
    (6, 13, &[1, 1, 1, 15, 21, 21]),
    (6, 16, &[1, 3, 1, 13, 27, 49]),
    (6, 19, &[1, 1, 1, 15, 7, 5]),
    (6, 22, &[1, 3, 1, 15, 13, 25]),
    (6, 25, &[1, 1, 5, 5, 19, 61]),
    (7, 1, &[1, 3, 7, 11, 23, 15, 103]),
    (7, 4, &[1, 3, 7, 13, 13, 15, 69]),
    (7, 7, &[1, 1, 3, 13, 7, 35, 63]),
    (7, 8, &[1, 3, 5, 9, 1, 25, 53]),
    (7, 14, &[1, 3, 1, 13, 9, 35, 107]),
    (7, 19, &[1, 3, 1, 5, 27, 61, 31]),
    (7, 21, &[1, 1, 5, 11, 19, 41, 61]),
    (7, 28, &[1, 3, 5, 3, 3, 13, 69]),
    (7, 31, &[1, 1, 7, 13, 1, 19, 1]),
    (7, 32, &[1, 3, 7, 5, 13, 19, 59]),
    (7, 37, &[1, 1, 3, 9, 25, 29, 41]),
    (7, 41, &[1, 3, 5, 13, 23, 1, 55]),
    (7, 42, &[1, 3, 7, 3, 13, 59, 17]),
    (7, 50, &[1, 3, 1, 3, 5, 53, 69]),
    (7, 55, &[1, 1, 5, 5, 23, 33, 13]),
    (7, 56, &[1, 1, 7, 7, 1, 61, 123]),
    (7, 59, &[1, 1, 7, 9, 13, 61, 49]),
    (7, 62, &[1, 3, 3, 5, 3, 55, 33]),
    (8, 14, &[1, 3, 1, 15, 31, 13, 49, 245]),
    (8, 21, &[1, 3, 5, 15, 31, 59, 63, 97]),
    (8, 22, &[1, 3, 1, 11, 11, 11, 77, 249]),
];

/// The 32 direction numbers v₁..v₃₂ of dimension `dim` (0-based), scaled by 2³²: the
/// recurrence of Bratley & Fox (1988) as written in Joe & Kuo (2008):
/// vᵢ = a₁vᵢ₋₁ ⊕ … ⊕ a_{s−1}vᵢ₋ₛ₊₁ ⊕ vᵢ₋ₛ ⊕ (vᵢ₋ₛ ≫ s).
fn direction_numbers(dim: usize) -> [u32; 32] {
    let mut v = [0_u32; 32];
    if dim == 0 {
        for (j, vj) in v.iter_mut().enumerate() {
            *vj = 1 << (31 - j);
        }
        return v;
    }
    let (s, a, m) = JOE_KUO[dim - 1];
    let s = s as usize;
    for j in 0..32 {
        if j < s {
            v[j] = m[j] << (31 - j);
        } else {
            let mut x = v[j - s] ^ (v[j - s] >> s);
            for k in 1..s {
                if (a >> (s - 1 - k)) & 1 == 1 {
                    x ^= v[j - k];
                }
            }
            v[j] = x;
        }
    }
    v
}

/// Sobol' sequence sampler (Sobol' 1967) with the Joe & Kuo (2008) direction numbers
/// (`new-joe-kuo-6.21201`), for at most [`SOBOL_MAX_DIMENSIONS`] = 40 dimensions.
///
/// Points are generated in Gray-code order (Antonov & Saleev 1979), 32 bits per coordinate.
/// Continuous genes take dimensions 1..=n in order; categorical genes take the following
/// dimensions and sample level ⌊u·k⌋ (plain sampling, not a stratified design). An integer
/// gene keeps its raw unit value (the study maps it to a level).
///
/// **The initial all-zero point is skipped**: the design is points 1, 2, …, `samples` of the
/// sequence, so dimension 1 starts 0.5, 0.75, 0.25, 0.375, … and dimension 2 starts 0.5, 0.25,
/// 0.75, 0.375, …. (The corner point is a poor design point. Owen (2020, "On dropping the
/// first Sobol' point") notes that dropping it spoils the balance of power-of-two prefixes;
/// here the first 2^m − 1 points still fall in distinct intervals of width 2^−m per
/// dimension.)
///
/// With `scramble`, every coordinate is XOR-ed with a seeded random 32-bit word per dimension
/// (a random digital shift; Dick & Pillichshammer 2010, *Digital Nets and Sequences*), which
/// keeps the net structure and makes the design a randomised quasi-Monte-Carlo sample.
#[derive(Debug, Clone)]
pub struct Sobol {
    n_continuous: usize,
    categorical: Vec<usize>,
    directions: Vec<[u32; 32]>,
    shift: Vec<u32>,
    state: Vec<u32>,
    index: u64,
    batches: Batches,
}

impl Sobol {
    /// A design of `samples` Sobol' points of `space`; `seed` is used only when `scramble`.
    ///
    /// # Errors
    /// [`OptimError::Unsupported`] when the space needs more than [`SOBOL_MAX_DIMENSIONS`]
    /// dimensions (continuous plus categorical genes) or has a gene with 0 levels;
    /// [`OptimError::Setting`] (`samples`) beyond 2³² − 1 points.
    pub fn new(
        space: Space,
        samples: usize,
        seed: u64,
        scramble: bool,
    ) -> Result<Self, OptimError> {
        check_levels("sobol", &space)?;
        let dims = space.n_continuous() + space.categorical.len();
        if dims > SOBOL_MAX_DIMENSIONS {
            return Err(OptimError::Unsupported {
                method: "sobol",
                what: format!(
                    "{dims} dimensions (the embedded Joe-Kuo direction numbers cover \
                     {SOBOL_MAX_DIMENSIONS})"
                ),
            });
        }
        if samples as u64 > u64::from(u32::MAX) {
            return Err(OptimError::Setting {
                key: "samples",
                value: samples.to_string(),
                reason: format!("at most {} Sobol' points", u32::MAX),
            });
        }
        let directions = (0..dims).map(direction_numbers).collect();
        let shift = if scramble {
            let mut rng = rng_from(seed, STREAM_SOBOL);
            (0..dims).map(|_| rng.random::<u32>()).collect()
        } else {
            vec![0; dims]
        };
        Ok(Self {
            n_continuous: space.n_continuous(),
            categorical: space.categorical,
            directions,
            shift,
            state: vec![0; dims],
            index: 0,
            batches: Batches::new(samples),
        })
    }

    /// The next point of the sequence (after the zero point, which is never returned).
    fn next_point(&mut self) -> Point {
        // Point i+1 = point i XOR v_c, c = position of the lowest zero bit of i.
        let c = self.index.trailing_ones() as usize;
        self.index += 1;
        for (x, v) in self.state.iter_mut().zip(&self.directions) {
            *x ^= v[c.min(31)];
        }
        let u = |d: usize| f64::from(self.state[d] ^ self.shift[d]) / 4_294_967_296.0;
        let unit = (0..self.n_continuous).map(u).collect();
        let level = self
            .categorical
            .iter()
            .enumerate()
            .map(|(g, &k)| {
                #[allow(
                    clippy::cast_possible_truncation,
                    clippy::cast_sign_loss,
                    clippy::cast_precision_loss
                )]
                let j = (u(self.n_continuous + g) * k as f64).floor() as usize;
                j.min(k - 1)
            })
            .collect();
        Point { unit, level }
    }
}

impl Design for Sobol {
    const NAME: &'static str = "sobol";

    fn batches(&mut self) -> &mut Batches {
        &mut self.batches
    }

    /// The next `count` points of the sequence: the batches ask for consecutive ranges, so
    /// `start` is always the number of points generated so far.
    fn make(&mut self, _start: usize, count: usize) -> Vec<Point> {
        (0..count).map(|_| self.next_point()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::drain;
    use super::*;
    use crate::optim::types::{rng_from, Continuous};
    use approx::assert_abs_diff_eq;

    #[test]
    fn sobol_first_points_match_the_published_sequence() {
        let mut sobol = Sobol::new(Space::real(3), 8, 0, false).unwrap();
        let points = drain(&mut sobol);
        let d1 = [0.5, 0.75, 0.25, 0.375, 0.875, 0.625, 0.125, 0.1875];
        let d2 = [0.5, 0.25, 0.75, 0.375, 0.875, 0.125, 0.625, 0.3125];
        // Dimension 3 (s = 2, a = 1, m = 1, 3), worked by hand from the recurrence.
        let d3 = [0.5, 0.25, 0.75, 0.625, 0.125, 0.875, 0.375, 0.9375];
        for (i, p) in points.iter().enumerate() {
            assert_abs_diff_eq!(p.unit[0], d1[i], epsilon = 1e-15);
            assert_abs_diff_eq!(p.unit[1], d2[i], epsilon = 1e-15);
            assert_abs_diff_eq!(p.unit[2], d3[i], epsilon = 1e-15);
        }
    }

    /// Points 100, 1000 and 1023 of the unscrambled 40-dimensional sequence, × 2³², as
    /// computed by `scipy.stats.qmc.Sobol(d=40, scramble=False)` (SciPy 1.17.1, which ships
    /// the same Joe & Kuo file): checks every embedded direction number and the recurrence
    /// up to v₁₀.
    #[test]
    fn sobol_matches_an_independent_implementation_in_40_dimensions() {
        const P100: [u64; 40] = [
            1778384896, 1107296256, 3321888768, 3120562176, 3791650816, 3187671040, 100663296,
            2046820352, 2717908992, 2986344448, 1979711488, 2919235584, 2046820352, 3657433088,
            1375731712, 2113929216, 2919235584, 3187671040, 3590324224, 1442840576, 3254779904,
            1711276032, 33554432, 2113929216, 100663296, 33554432, 4060086272, 2852126720,
            1040187392, 3120562176, 3053453312, 1778384896, 1107296256, 1107296256, 1577058304,
            2852126720, 4194304000, 2046820352, 3858759680, 570425344,
        ];
        const P1000: [u64; 40] = [
            943718400, 415236096, 2227175424, 2906652672, 1203765248, 3896508416, 197132288,
            3862953984, 2151677952, 297795584, 364904448, 1094713344, 692060160, 1648361472,
            616562688, 1589641216, 3091202048, 1480589312, 4257218560, 3116367872, 2243952640,
            2361393152, 4081057792, 2319450112, 2503999488, 3896508416, 171966464, 4206886912,
            255852544, 1463812096, 633339904, 624951296, 1270874112, 2545942528, 3443523584,
            3309305856, 3644850176, 3569352704, 1321205760, 2059403264,
        ];
        const P1023: [u64; 40] = [
            4194304, 3233808384, 2629828608, 624951296, 801112064, 1883242496, 599785472,
            2654994432, 1480589312, 3653238784, 2915041280, 155189248, 557842432, 2856321024,
            1556086784, 1992294400, 1346371584, 3762290688, 2512388096, 1371537408, 3720347648,
            79691776, 3409969152, 843055104, 1027604480, 1614807040, 2185232384, 3267362816,
            3611295744, 1866465280, 3988783104, 2638217216, 1941962752, 3753902080, 1430257664,
            3711959040, 4047503360, 4240441344, 3871342592, 2998927360,
        ];
        let points = drain(&mut Sobol::new(Space::real(40), 1023, 0, false).unwrap());
        for (index, expect) in [(100, P100), (1000, P1000), (1023, P1023)] {
            // Point i of the sequence is the (i − 1)-th asked: the zero point is skipped.
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let got: Vec<u64> = points[index - 1]
                .unit
                .iter()
                .map(|u| (u * 4_294_967_296.0) as u64)
                .collect();
            assert_eq!(got, expect.to_vec(), "point {index}");
        }
    }

    /// Every prefix of 2^m − 1 points lies in distinct intervals of width 2^−m, in all 40
    /// dimensions (a direction-number typo breaks this), with and without the digital shift.
    #[test]
    fn sobol_prefixes_are_stratified_in_all_dimensions() {
        let m = 10;
        let n = (1 << m) - 1;
        for scramble in [false, true] {
            let mut sobol = Sobol::new(Space::real(SOBOL_MAX_DIMENSIONS), n, 11, scramble).unwrap();
            let points = drain(&mut sobol);
            for d in 0..SOBOL_MAX_DIMENSIONS {
                let mut seen = vec![false; 1 << m];
                for p in &points {
                    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
                    let b = (p.unit[d] * f64::from(1 << m)).floor() as usize;
                    assert!(
                        !seen[b],
                        "dimension {d}, scramble {scramble}: bin {b} twice"
                    );
                    seen[b] = true;
                }
            }
        }
    }

    /// Star discrepancy of a 2-D point set over anchored boxes whose corners are at the
    /// points' coordinates (exact up to the choice between open and closed boxes).
    fn star_discrepancy(points: &[[f64; 2]]) -> f64 {
        let mut xs: Vec<f64> = points.iter().map(|p| p[0]).chain([1.0]).collect();
        let mut ys: Vec<f64> = points.iter().map(|p| p[1]).chain([1.0]).collect();
        xs.sort_by(f64::total_cmp);
        ys.sort_by(f64::total_cmp);
        #[allow(clippy::cast_precision_loss)]
        let n = points.len() as f64;
        let mut worst: f64 = 0.0;
        for &a in &xs {
            for &b in &ys {
                let open = points.iter().filter(|p| p[0] < a && p[1] < b).count();
                let closed = points.iter().filter(|p| p[0] <= a && p[1] <= b).count();
                #[allow(clippy::cast_precision_loss)]
                let (o, c) = (open as f64 / n, closed as f64 / n);
                worst = worst.max((a * b - o).abs()).max((c - a * b).abs());
            }
        }
        worst
    }

    #[test]
    fn sobol_has_lower_star_discrepancy_than_random() {
        let n = 256;
        let sobol: Vec<[f64; 2]> = drain(&mut Sobol::new(Space::real(2), n, 0, false).unwrap())
            .iter()
            .map(|p| [p.unit[0], p.unit[1]])
            .collect();
        let d_sobol = star_discrepancy(&sobol);
        let mut d_random = 0.0;
        for seed in 0..4 {
            let mut rng = rng_from(seed, 99);
            let random: Vec<[f64; 2]> = (0..n).map(|_| [rng.random(), rng.random()]).collect();
            d_random += star_discrepancy(&random) / 4.0;
        }
        // Measured: Sobol' 0.0146 (0.0161 with a digital shift) vs random 0.061–0.078.
        assert!(d_sobol < 0.02, "Sobol' D* = {d_sobol}");
        assert!(
            d_sobol < 0.4 * d_random,
            "Sobol' {d_sobol} vs random {d_random}"
        );
    }

    #[test]
    fn sobol_scramble_is_seeded_and_categorical_levels_are_in_range() {
        let space = Space {
            continuous: vec![Continuous::Real; 2],
            categorical: vec![3],
        };
        let a = drain(&mut Sobol::new(space.clone(), 100, 1, true).unwrap());
        let b = drain(&mut Sobol::new(space.clone(), 100, 1, true).unwrap());
        let c = drain(&mut Sobol::new(space.clone(), 100, 2, true).unwrap());
        let plain = drain(&mut Sobol::new(space, 100, 1, false).unwrap());
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_ne!(a, plain);
        for p in a.iter().chain(&plain) {
            assert!(p.level[0] < 3);
            assert!(p.unit.iter().all(|u| (0.0..1.0).contains(u)));
        }
        // Unscrambled third dimension (0.5, 0.25, 0.75, …) → levels 1, 0, 2, ….
        assert_eq!(plain[0].level[0], 1);
        assert_eq!(plain[1].level[0], 0);
        assert_eq!(plain[2].level[0], 2);
        for j in 0..3 {
            let count = plain.iter().filter(|p| p.level[0] == j).count();
            assert!((30..=37).contains(&count), "level {j}: {count}");
        }
    }

    #[test]
    fn sobol_refuses_too_many_dimensions() {
        assert!(Sobol::new(Space::real(SOBOL_MAX_DIMENSIONS), 4, 0, false).is_ok());
        let space = Space {
            continuous: vec![Continuous::Real; SOBOL_MAX_DIMENSIONS],
            categorical: vec![2],
        };
        assert!(matches!(
            Sobol::new(space, 4, 0, false),
            Err(OptimError::Unsupported {
                method: "sobol",
                ..
            })
        ));
    }
}
