//! The embedded Runge-Kutta pairs the integrator runs, as data: Dormand & Prince's
//! 5(4) (Hairer's DOPRI5) and 8(5,3) (Hairer's DOP853). Both are explicit, FSAL and
//! adaptive; a [`Tableau`] gives the coefficients, the error estimate, the step
//! controller's constants and the dense output, so the scalar integrator
//! ([`crate::method::rk::Solver`]) and the lane engine ([`crate::solve::lanes`]) run either with
//! the same code (and so agree bit for bit).
//!
//! Stage slots: slot 0 holds f at the step's start (the previous step's last slot),
//! slots 1..S-2 the stages, and the last slot f(t + h, y_new), whose row of A is b.

// The published coefficients are kept digit for digit, to be checked against Hairer's
// dop853.f; the compiler rounds them to the nearest f64.
#![allow(clippy::excessive_precision)]

use nalgebra::SVector;

/// Widest table (DOP853 with its three dense-output stages).
pub const MAX_STAGES: usize = 16;

/// The dense output of one step as nested-Horner coefficients: y(t_old + s h) =
/// y_old + s (r0 + (1-s) (r1 + s (r2 + (1-s) (r3 + ...)))) with `n` coefficients
/// (Hairer's contd5 and contd8 in one form).
#[derive(Debug, Clone, Copy)]
pub struct Dense<const N: usize> {
    pub r: [SVector<f64, N>; 7],
    pub n: usize,
}

impl<const N: usize> Dense<N> {
    /// The interpolant at step fraction s (0 at the step's start, 1 at its end).
    #[inline]
    pub fn eval(&self, y_old: &SVector<f64, N>, s: f64) -> SVector<f64, N> {
        let s1 = 1.0 - s;
        let mut acc = self.r[self.n - 1];
        for i in (0..self.n - 1).rev() {
            acc = self.r[i] + acc * if i % 2 == 0 { s1 } else { s };
        }
        y_old + acc * s
    }

    /// Component `i` of the interpolant (bit for bit that of [`Dense::eval`]) and its
    /// slope d/ds at step fraction s (forward differentiation of the nested form).
    #[inline]
    pub fn eval_component_slope(&self, y_old: &SVector<f64, N>, s: f64, i: usize) -> (f64, f64) {
        let s1 = 1.0 - s;
        let (mut acc, mut dacc) = (self.r[self.n - 1][i], 0.0);
        for j in (0..self.n - 1).rev() {
            // acc <- r_j + acc f with f = 1 - s (j even) or s (j odd), df/ds = -1 or +1.
            let (f, df) = if j % 2 == 0 { (s1, -1.0) } else { (s, 1.0) };
            dacc = dacc * f + acc * df;
            acc = self.r[j][i] + acc * f;
        }
        (y_old[i] + acc * s, dacc * s + acc)
    }
}

/// What the integrator needs of an embedded pair.
pub trait Tableau: Copy + Default + Send + Sync + 'static {
    /// Name in messages and benches.
    const NAME: &'static str;
    /// Stage slots per step, the FSAL slot included (7 for DOPRI5, 13 for DOP853).
    const S: usize;
    /// Storage for the S slots.
    type Stages<T: Copy>: Copy + AsRef<[T]> + AsMut<[T]>;
    fn stages<T: Copy>(v: T) -> Self::Stages<T>;
    /// Nodes c_i (slot i is evaluated at t + c_i h; c = 1 is taken as t + h exactly).
    const C: [f64; MAX_STAGES];
    /// a_ij: row i holds the weights of slots 0..i; row S-1 is b (FSAL).
    const A: [[f64; MAX_STAGES]; MAX_STAGES];
    /// The propagated solution's weights (slots 0..S-1).
    const B: [f64; MAX_STAGES];

    /// The time slot `s` is evaluated at in a step of size `h` from `t` (s): t + c_s h,
    /// with c = 1 taken as t + h exactly, so that the last slots land on the step's end.
    #[inline(always)]
    fn stage_time(s: usize, t: f64, h: f64) -> f64 {
        if Self::C[s] == 1.0 {
            t + h
        } else {
            t + Self::C[s] * h
        }
    }

    /// Step controller (Hairer's defaults for the pair): safety factor, bounds of the
    /// step ratio h_new / h, the PI controller's exponent beta and the error exponent
    /// 1 / (q + 1) - 0.75 beta (DOPRI5) or 1 / (q + 1) - 0.2 beta (DOP853).
    const SAFE: f64;
    const FAC_MIN: f64;
    const FAC_MAX: f64;
    const BETA: f64;
    const EXPO1: f64;
    /// 1 / (order + 1) of Hairer's initial-step guess (iord).
    const INV_ORDER: f64;
    /// The number of dense-output stages beyond the step's own (3 for DOP853).
    const DENSE_EXTRA: u64;
    /// Coefficients per component of the dense output ([`Dense::n`]: 4 DOPRI5, 7 DOP853).
    const DENSE_COEFFS: usize;

    /// The error estimate's parts of one component from its stage values `k(j)`
    /// (unscaled): DOPRI5 returns [h sum e_j k_j, 0], DOP853 the 5th- and 3rd-order
    /// estimates without h.
    fn component_error(k: impl Fn(usize) -> f64, h: f64) -> [f64; 2];
    /// The error ratio from the sums over components of the squared scaled parts.
    fn error_ratio(sums: [f64; 2], h: f64, n: usize) -> f64;

    /// One component of the dense output (its coefficients, zeros past [`Dense::n`]) from
    /// the step's size h, the component's ends and its slot values `k(j)` alone: the
    /// arithmetic of [`Tableau::dense`] on that component, bit for bit. None for pairs
    /// whose dense output needs extra stages (DOP853).
    fn dense_component(h: f64, y_old: f64, y_new: f64, k: impl Fn(usize) -> f64) -> Option<[f64; 7]>;

    /// The dense output of an accepted step from its slots `k` (len S); `f` evaluates
    /// the right-hand side for the extra stages of pairs that need them.
    fn dense<const N: usize>(
        t_old: f64,
        h: f64,
        y_old: &SVector<f64, N>,
        y_new: &SVector<f64, N>,
        k: &[SVector<f64, N>],
        f: impl FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
    ) -> Dense<N>;
}

/// A table padded with zeros to MAX_STAGES x MAX_STAGES.
const fn pad<const R: usize, const K: usize>(rows: [[f64; K]; R]) -> [[f64; MAX_STAGES]; MAX_STAGES] {
    let mut out = [[0.0; MAX_STAGES]; MAX_STAGES];
    let mut i = 0;
    while i < R {
        let mut j = 0;
        while j < K {
            out[i][j] = rows[i][j];
            j += 1;
        }
        i += 1;
    }
    out
}

const fn pad1<const K: usize>(v: [f64; K]) -> [f64; MAX_STAGES] {
    let mut out = [0.0; MAX_STAGES];
    let mut j = 0;
    while j < K {
        out[j] = v[j];
        j += 1;
    }
    out
}

// ------------------------------------------------------------------ DOPRI5

/// Dormand & Prince 5(4), Hairer's DOPRI5: 6 new stages per step, the PI controller,
/// Shampine's 4th-order dense output.
#[derive(Debug, Clone, Copy, Default)]
pub struct Dopri5;

/// Error weights b - b_hat (5th minus embedded 4th order).
pub const DOPRI5_E: [f64; 7] =
    [71.0 / 57600.0, 0.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0];
/// Shampine's dense-output coefficients (Hairer's d1..d7).
pub const DOPRI5_D: [f64; 7] = [
    -12715105075.0 / 11282082432.0,
    0.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

impl Tableau for Dopri5 {
    const NAME: &'static str = "DOPRI5";
    const S: usize = 7;
    type Stages<T: Copy> = [T; 7];
    #[inline(always)]
    fn stages<T: Copy>(v: T) -> [T; 7] {
        [v; 7]
    }
    const C: [f64; MAX_STAGES] = pad1([0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0]);
    const A: [[f64; MAX_STAGES]; MAX_STAGES] = pad([
        [0.0; 6],
        [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
        [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
        [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0, 0.0],
        [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0.0],
        [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0],
    ]);
    const B: [f64; MAX_STAGES] =
        pad1([35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0, 0.0]);
    const SAFE: f64 = 0.9;
    const FAC_MIN: f64 = 0.2;
    const FAC_MAX: f64 = 10.0;
    const BETA: f64 = 0.04;
    const EXPO1: f64 = 0.2 - 0.04 * 0.75;
    const INV_ORDER: f64 = 0.2;
    const DENSE_EXTRA: u64 = 0;
    const DENSE_COEFFS: usize = 4;

    #[inline(always)]
    fn component_error(k: impl Fn(usize) -> f64, h: f64) -> [f64; 2] {
        let mut e = k(0) * DOPRI5_E[0];
        for j in 2..7 {
            e += k(j) * DOPRI5_E[j];
        }
        [e * h, 0.0]
    }

    #[inline(always)]
    fn error_ratio(sums: [f64; 2], _h: f64, n: usize) -> f64 {
        (sums[0] / n as f64).sqrt()
    }

    #[inline]
    fn dense<const N: usize>(
        _t_old: f64,
        h: f64,
        y_old: &SVector<f64, N>,
        y_new: &SVector<f64, N>,
        k: &[SVector<f64, N>],
        _f: impl FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
    ) -> Dense<N> {
        let mut r = [SVector::zeros(); 7];
        for c in 0..N {
            let rc = Self::dense_component(h, y_old[c], y_new[c], |j| k[j][c]).expect("DOPRI5 needs no extra stage");
            for (rj, v) in r.iter_mut().zip(rc) {
                rj[c] = v;
            }
        }
        Dense { r, n: 4 }
    }

    /// Shampine's coefficients of one component: ydiff, bspl, ydiff - h k7 - bspl and
    /// h sum d_j k_j (Hairer's contd5).
    #[inline(always)]
    fn dense_component(h: f64, y_old: f64, y_new: f64, k: impl Fn(usize) -> f64) -> Option<[f64; 7]> {
        let ydiff = y_new - y_old;
        let bspl = k(0) * h - ydiff;
        let r4 = ydiff - k(6) * h - bspl;
        let mut r5 = k(0) * DOPRI5_D[0];
        for i in 2..7 {
            r5 += k(i) * DOPRI5_D[i];
        }
        r5 *= h;
        Some([ydiff, bspl, r4, r5, 0.0, 0.0, 0.0])
    }
}

// ------------------------------------------------------------------ DOP853

/// Dormand & Prince 8(5,3), Hairer's DOP853: 11 new stages per step, an error
/// estimate blending 5th- and 3rd-order parts, a 7th-order dense output from three
/// more stages (computed only for steps that need it). Coefficients as in Hairer's
/// dop853.f (and scipy's `dop853_coefficients.py`).
#[derive(Debug, Clone, Copy, Default)]
pub struct Dop853;

/// The 5th-order error weights (slots 0..11).
pub const DOP853_E5: [f64; 12] = [
    0.1312004499419488073250102996e-1,
    0.0,
    0.0,
    0.0,
    0.0,
    -0.1225156446376204440720569753e+1,
    -0.4957589496572501915214079952,
    0.1664377182454986536961530415e+1,
    -0.3503288487499736816886487290,
    0.3341791187130174790297318841,
    0.8192320648511571246570742613e-1,
    -0.2235530786388629525884427845e-1,
];
/// b - bhh: the 3rd-order error weights (Hairer's bhh1, bhh2, bhh3 on slots 0, 8, 11).
const BHH: [f64; 3] =
    [0.244094488188976377952755905512, 0.733846688281611857341361741547, 0.220588235294117647058823529412e-1];
/// The dense output's d coefficients (4 rows over the 16 extended slots).
pub const DOP853_D: [[f64; MAX_STAGES]; 4] = [
    [
        -0.84289382761090128651353491142e+1,
        0.0,
        0.0,
        0.0,
        0.0,
        0.56671495351937776962531783590,
        -0.30689499459498916912797304727e+1,
        0.23846676565120698287728149680e+1,
        0.21170345824450282767155149946e+1,
        -0.87139158377797299206789907490,
        0.22404374302607882758541771650e+1,
        0.63157877876946881815570249290,
        -0.88990336451333310820698117400e-1,
        0.18148505520854727256656404962e+2,
        -0.91946323924783554000451984436e+1,
        -0.44360363875948939664310572000e+1,
    ],
    [
        0.10427508642579134603413151009e+2,
        0.0,
        0.0,
        0.0,
        0.0,
        0.24228349177525818288430175319e+3,
        0.16520045171727028198505394887e+3,
        -0.37454675472269020279518312152e+3,
        -0.22113666853125306036270938578e+2,
        0.77334326684722638389603898808e+1,
        -0.30674084731089398182061213626e+2,
        -0.93321305264302278729567221706e+1,
        0.15697238121770843886131091075e+2,
        -0.31139403219565177677282850411e+2,
        -0.93529243588444783865713862664e+1,
        0.35816841486394083752465898540e+2,
    ],
    [
        0.19985053242002433820987653617e+2,
        0.0,
        0.0,
        0.0,
        0.0,
        -0.38703730874935176555105901742e+3,
        -0.18917813819516756882830838328e+3,
        0.52780815920542364900561016686e+3,
        -0.11573902539959630126141871134e+2,
        0.68812326946963000169666922661e+1,
        -0.10006050966910838403183860980e+1,
        0.77771377980534432092869265740,
        -0.27782057523535084065932004339e+1,
        -0.60196695231264120758267380846e+2,
        0.84320405506677161018159903784e+2,
        0.11992291136182789328035130030e+2,
    ],
    [
        -0.25693933462703749003312586129e+2,
        0.0,
        0.0,
        0.0,
        0.0,
        -0.15418974869023643374053993627e+3,
        -0.23152937917604549567536039109e+3,
        0.35763911791061412378285349910e+3,
        0.93405324183624310003907691704e+2,
        -0.37458323136451633156875139351e+2,
        0.10409964950896230045147246184e+3,
        0.29840293426660503123344363579e+2,
        -0.43533456590011143754432175058e+2,
        0.96324553959188282948394950600e+2,
        -0.39177261675615439165231486172e+2,
        -0.14972683625798562581422125276e+3,
    ],
];

const DOP853_B: [f64; 12] = [
    5.42937341165687622380535766363e-2,
    0.0,
    0.0,
    0.0,
    0.0,
    4.45031289275240888144113950566,
    1.89151789931450038304281599044,
    -5.8012039600105847814672114227,
    3.1116436695781989440891606237e-1,
    -1.52160949662516078556178806805e-1,
    2.01365400804030348374776537501e-1,
    4.47106157277725905176885569043e-2,
];

impl Tableau for Dop853 {
    const NAME: &'static str = "DOP853";
    const S: usize = 13;
    type Stages<T: Copy> = [T; 13];
    #[inline(always)]
    fn stages<T: Copy>(v: T) -> [T; 13] {
        [v; 13]
    }
    const C: [f64; MAX_STAGES] = [
        0.0,
        0.526001519587677318785587544488e-01,
        0.789002279381515978178381316732e-01,
        0.118350341907227396726757197510,
        0.281649658092772603273242802490,
        0.333333333333333333333333333333,
        0.25,
        0.307692307692307692307692307692,
        0.651282051282051282051282051282,
        0.6,
        0.857142857142857142857142857142,
        1.0,
        1.0,
        0.1,
        0.2,
        0.777777777777777777777777777778,
    ];
    const A: [[f64; MAX_STAGES]; MAX_STAGES] = {
        let mut a = [[0.0; MAX_STAGES]; MAX_STAGES];
        a[1][0] = 5.26001519587677318785587544488e-2;
        a[2][0] = 1.97250569845378994544595329183e-2;
        a[2][1] = 5.91751709536136983633785987549e-2;
        a[3][0] = 2.95875854768068491816892993775e-2;
        a[3][2] = 8.87627564304205475450678981324e-2;
        a[4][0] = 2.41365134159266685502369798665e-1;
        a[4][2] = -8.84549479328286085344864962717e-1;
        a[4][3] = 9.24834003261792003115737966543e-1;
        a[5][0] = 3.7037037037037037037037037037e-2;
        a[5][3] = 1.70828608729473871279604482173e-1;
        a[5][4] = 1.25467687566822425016691814123e-1;
        a[6][0] = 3.7109375e-2;
        a[6][3] = 1.70252211019544039314978060272e-1;
        a[6][4] = 6.02165389804559606850219397283e-2;
        a[6][5] = -1.7578125e-2;
        a[7][0] = 3.70920001185047927108779319836e-2;
        a[7][3] = 1.70383925712239993810214054705e-1;
        a[7][4] = 1.07262030446373284651809199168e-1;
        a[7][5] = -1.53194377486244017527936158236e-2;
        a[7][6] = 8.27378916381402288758473766002e-3;
        a[8][0] = 6.24110958716075717114429577812e-1;
        a[8][3] = -3.36089262944694129406857109825;
        a[8][4] = -8.68219346841726006818189891453e-1;
        a[8][5] = 2.75920996994467083049415600797e1;
        a[8][6] = 2.01540675504778934086186788979e1;
        a[8][7] = -4.34898841810699588477366255144e1;
        a[9][0] = 4.77662536438264365890433908527e-1;
        a[9][3] = -2.48811461997166764192642586468;
        a[9][4] = -5.90290826836842996371446475743e-1;
        a[9][5] = 2.12300514481811942347288949897e1;
        a[9][6] = 1.52792336328824235832596922938e1;
        a[9][7] = -3.32882109689848629194453265587e1;
        a[9][8] = -2.03312017085086261358222928593e-2;
        a[10][0] = -9.3714243008598732571704021658e-1;
        a[10][3] = 5.18637242884406370830023853209;
        a[10][4] = 1.09143734899672957818500254654;
        a[10][5] = -8.14978701074692612513997267357;
        a[10][6] = -1.85200656599969598641566180701e1;
        a[10][7] = 2.27394870993505042818970056734e1;
        a[10][8] = 2.49360555267965238987089396762;
        a[10][9] = -3.0467644718982195003823669022;
        a[11][0] = 2.27331014751653820792359768449;
        a[11][3] = -1.05344954667372501984066689879e1;
        a[11][4] = -2.00087205822486249909675718444;
        a[11][5] = -1.79589318631187989172765950534e1;
        a[11][6] = 2.79488845294199600508499808837e1;
        a[11][7] = -2.85899827713502369474065508674;
        a[11][8] = -8.87285693353062954433549289258;
        a[11][9] = 1.23605671757943030647266201528e1;
        a[11][10] = 6.43392746015763530355970484046e-1;
        // Row 12 = b: the FSAL slot f(t + h, y_new).
        let mut j = 0;
        while j < 12 {
            a[12][j] = DOP853_B[j];
            j += 1;
        }
        // The dense output's three extra stages.
        a[13][0] = 5.61675022830479523392909219681e-2;
        a[13][6] = 2.53500210216624811088794765333e-1;
        a[13][7] = -2.46239037470802489917441475441e-1;
        a[13][8] = -1.24191423263816360469010140626e-1;
        a[13][9] = 1.5329179827876569731206322685e-1;
        a[13][10] = 8.20105229563468988491666602057e-3;
        a[13][11] = 7.56789766054569976138603589584e-3;
        a[13][12] = -8.298e-3;
        a[14][0] = 3.18346481635021405060768473261e-2;
        a[14][5] = 2.83009096723667755288322961402e-2;
        a[14][6] = 5.35419883074385676223797384372e-2;
        a[14][7] = -5.49237485713909884646569340306e-2;
        a[14][10] = -1.08347328697249322858509316994e-4;
        a[14][11] = 3.82571090835658412954920192323e-4;
        a[14][12] = -3.40465008687404560802977114492e-4;
        a[14][13] = 1.41312443674632500278074618366e-1;
        a[15][0] = -4.28896301583791923408573538692e-1;
        a[15][5] = -4.69762141536116384314449447206;
        a[15][6] = 7.68342119606259904184240953878;
        a[15][7] = 4.06898981839711007970213554331;
        a[15][8] = 3.56727187455281109270669543021e-1;
        a[15][12] = -1.39902416515901462129418009734e-3;
        a[15][13] = 2.9475147891527723389556272149;
        a[15][14] = -9.15095847217987001081870187138;
        a
    };
    const B: [f64; MAX_STAGES] = pad1(DOP853_B);
    // Hairer's DOP853 defaults: safe 0.9, 1/3 <= h_new / h <= 6, no PI part.
    const SAFE: f64 = 0.9;
    const FAC_MIN: f64 = 0.333;
    const FAC_MAX: f64 = 6.0;
    const BETA: f64 = 0.0;
    const EXPO1: f64 = 1.0 / 8.0;
    const INV_ORDER: f64 = 1.0 / 8.0;
    const DENSE_EXTRA: u64 = 3;
    const DENSE_COEFFS: usize = 7;

    #[inline(always)]
    fn component_error(k: impl Fn(usize) -> f64, _h: f64) -> [f64; 2] {
        let mut e5 = k(0) * DOP853_E5[0];
        for j in 5..12 {
            e5 += k(j) * DOP853_E5[j];
        }
        // b . k - bhh . k: the propagated increment less the 3rd-order one.
        let mut bk = k(0) * DOP853_B[0];
        for j in 5..12 {
            bk += k(j) * DOP853_B[j];
        }
        let e3 = bk - BHH[0] * k(0) - BHH[1] * k(8) - BHH[2] * k(11);
        [e5, e3]
    }

    #[inline(always)]
    fn error_ratio(sums: [f64; 2], h: f64, n: usize) -> f64 {
        let deno = sums[0] + 0.01 * sums[1];
        let deno = if deno > 0.0 { deno } else { 1.0 };
        h.abs() * sums[0] * (1.0 / (n as f64 * deno)).sqrt()
    }

    fn dense_component(_h: f64, _y_old: f64, _y_new: f64, _k: impl Fn(usize) -> f64) -> Option<[f64; 7]> {
        None
    }

    fn dense<const N: usize>(
        t_old: f64,
        h: f64,
        y_old: &SVector<f64, N>,
        y_new: &SVector<f64, N>,
        k: &[SVector<f64, N>],
        mut f: impl FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
    ) -> Dense<N> {
        let a = &Self::A;
        let mut kx = [SVector::<f64, N>::zeros(); MAX_STAGES];
        kx[..13].copy_from_slice(&k[..13]);
        for s in 13..16 {
            let mut ys = *y_old;
            for j in 0..s {
                if a[s][j] != 0.0 {
                    ys += kx[j] * (a[s][j] * h);
                }
            }
            kx[s] = f(t_old + Self::C[s] * h, &ys);
        }
        let dy = y_new - y_old;
        let bspl = kx[0] * h - dy;
        let mut r = [dy, bspl, dy - kx[12] * h - bspl, dy, dy, dy, dy];
        for (row, d) in DOP853_D.iter().enumerate() {
            let mut acc = SVector::<f64, N>::zeros();
            for j in 0..16 {
                if d[j] != 0.0 {
                    acc += kx[j] * d[j];
                }
            }
            r[3 + row] = acc * h;
        }
        Dense { r, n: 7 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row_sums_are_nodes<T: Tableau>(rows: usize) {
        for i in 0..rows {
            let s: f64 = T::A[i].iter().sum();
            assert!((s - T::C[i]).abs() < 1e-14, "{} row {i}: sum a = {s}, c = {}", T::NAME, T::C[i]);
        }
        // FSAL: the last slot's row is b, at c = 1.
        assert_eq!(T::C[T::S - 1], 1.0);
        for j in 0..MAX_STAGES {
            assert_eq!(T::A[T::S - 1][j], T::B[j], "{} FSAL row", T::NAME);
        }
    }

    #[test]
    fn dense_slope_is_the_derivative_of_the_dense_value() {
        // Any coefficients: the slope from forward differentiation against a centred
        // difference of the value, for both layouts (4 and 7 coefficients).
        for n in [4, 7] {
            let r = std::array::from_fn(|j| SVector::<f64, 2>::new(0.3 * j as f64 - 1.0, (j as f64).sin()));
            let d = Dense { r, n };
            let y0 = SVector::<f64, 2>::new(0.5, -0.25);
            for s in [0.0, 0.13, 0.5, 0.91, 1.0] {
                for i in 0..2 {
                    let (v, slope) = d.eval_component_slope(&y0, s, i);
                    assert_eq!(v, d.eval(&y0, s)[i]);
                    let e = 1e-6;
                    let fd = (d.eval(&y0, s + e)[i] - d.eval(&y0, s - e)[i]) / (2.0 * e);
                    assert!((slope - fd).abs() < 1e-7, "n {n} s {s}: {slope} vs {fd}");
                }
            }
        }
    }

    #[test]
    fn rows_sum_to_nodes() {
        row_sums_are_nodes::<Dopri5>(7);
        row_sums_are_nodes::<Dop853>(16);
    }

    #[test]
    fn dop853_weights_meet_the_quadrature_conditions_to_order_eight() {
        // sum b_i c_i^(q-1) = 1/q for q = 1..8, and not for q = 9.
        for q in 1..=8 {
            let s: f64 = (0..12).map(|i| Dop853::B[i] * Dop853::C[i].powi(q - 1)).sum();
            assert!((s - 1.0 / q as f64).abs() < 1e-13, "q = {q}: {s}");
        }
        let s9: f64 = (0..12).map(|i| Dop853::B[i] * Dop853::C[i].powi(8)).sum();
        assert!((s9 - 1.0 / 9.0).abs() > 1e-8);
        // A tree of order 3 and one of order 4: sum b a c = 1/6, sum b c a c = 1/8.
        let ac = |i: usize| (0..12).map(|j| Dop853::A[i][j] * Dop853::C[j]).sum::<f64>();
        let s: f64 = (0..12).map(|i| Dop853::B[i] * ac(i)).sum();
        assert!((s - 1.0 / 6.0).abs() < 1e-13, "{s}");
        let s: f64 = (0..12).map(|i| Dop853::B[i] * Dop853::C[i] * ac(i)).sum();
        assert!((s - 1.0 / 8.0).abs() < 1e-13, "{s}");
        // The error weights of a consistent pair sum to zero (both solutions are order >= 1).
        assert!(DOP853_E5.iter().sum::<f64>().abs() < 1e-14);
        let b_sum: f64 = DOP853_B.iter().sum();
        assert!((b_sum - 1.0).abs() < 1e-14);
        assert!((b_sum - BHH.iter().sum::<f64>()).abs() < 1e-14, "3rd-order weights sum to 1");
    }
}
