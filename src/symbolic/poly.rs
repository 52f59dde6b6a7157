//! Expansion of an expression into a canonical sparse polynomial
//! ([`Poly`]) over symbols ([`Sym`]): parameters, joint angles, velocities,
//! time, `cos q_k`, `sin q_k`, and opaque subterms (anything that is not a
//! polynomial, e.g. `sqrt(..)`, `x / y`, `sin(m1)`).
//!
//! With [`ExpandOptions::trig`], `sin`/`cos` of an integer combination of
//! joint angles plus a constant are expanded by the angle-addition formulas
//! into polynomials in `cos q_k`, `sin q_k`, and `sin^2 q_k` is rewritten to
//! `1 - cos^2 q_k`; the result is canonical modulo `sin^2 + cos^2 = 1`, so a
//! trigonometric polynomial identity becomes a coefficient-wise comparison.

use std::collections::{BTreeMap, HashMap};

use serde::Serialize;

use super::error::SymbolicError;
use super::expr::{ExprId, ExprPool, Node};

/// A polynomial variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub enum Sym {
    /// Parameter `i`.
    Param(u32),
    /// `cos q_k`.
    Cos(u32),
    /// `sin q_k`.
    Sin(u32),
    /// Joint angle `q_k` appearing polynomially.
    Q(u32),
    /// Joint velocity `q'_k`.
    Dq(u32),
    /// Time.
    Time,
    /// A non-polynomial subterm, by its node id.
    Opaque(ExprId),
}

/// A monomial: symbols with positive exponents, sorted by symbol.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default, Serialize)]
pub struct Monomial(pub Vec<(Sym, u32)>);

impl Monomial {
    fn mul(&self, o: &Monomial) -> Monomial {
        let mut out: Vec<(Sym, u32)> = Vec::with_capacity(self.0.len() + o.0.len());
        let (mut i, mut j) = (0, 0);
        while i < self.0.len() || j < o.0.len() {
            match (self.0.get(i), o.0.get(j)) {
                (Some(&(a, ea)), Some(&(b, eb))) if a == b => {
                    out.push((a, ea + eb));
                    i += 1;
                    j += 1;
                }
                (Some(&(a, ea)), Some(&(b, _))) if a < b => {
                    out.push((a, ea));
                    i += 1;
                }
                (Some(_), Some(&(b, eb))) => {
                    out.push((b, eb));
                    j += 1;
                }
                (Some(&x), None) => {
                    out.push(x);
                    i += 1;
                }
                (None, Some(&x)) => {
                    out.push(x);
                    j += 1;
                }
                (None, None) => break,
            }
        }
        Monomial(out)
    }

    /// Total degree.
    pub fn degree(&self) -> u32 {
        self.0.iter().map(|&(_, e)| e).sum()
    }

    /// Exponent of `s` (0 if absent).
    pub fn exponent(&self, s: Sym) -> u32 {
        self.0
            .iter()
            .find(|&&(x, _)| x == s)
            .map(|&(_, e)| e)
            .unwrap_or(0)
    }
}

/// A sparse polynomial: monomial -> coefficient, plus `scale`, an upper
/// estimate of the magnitudes that were combined into the coefficients
/// (used to tell rounding residue from a true nonzero coefficient).
#[derive(Clone, Debug, PartialEq, Default, Serialize)]
pub struct Poly {
    /// Terms, in canonical (sorted) order; no zero coefficients.
    pub terms: BTreeMap<Monomial, f64>,
    /// Largest magnitude of any coefficient combined so far.
    pub scale: f64,
}

impl Poly {
    /// The constant polynomial `c`.
    pub fn constant(c: f64) -> Poly {
        let mut terms = BTreeMap::new();
        if c != 0.0 {
            terms.insert(Monomial::default(), c);
        }
        Poly {
            terms,
            scale: c.abs(),
        }
    }

    /// The polynomial `s`.
    pub fn sym(s: Sym) -> Poly {
        let mut terms = BTreeMap::new();
        terms.insert(Monomial(vec![(s, 1)]), 1.0);
        Poly { terms, scale: 1.0 }
    }

    /// The constant value if the polynomial has no symbols.
    pub fn as_const(&self) -> Option<f64> {
        match self.terms.len() {
            0 => Some(0.0),
            1 => self
                .terms
                .get(&Monomial::default())
                .copied(),
            _ => None,
        }
    }

    /// `self + k * o`.
    pub fn add_scaled(&self, o: &Poly, k: f64) -> Poly {
        let mut terms = self.terms.clone();
        for (m, &c) in &o.terms {
            let e = terms.entry(m.clone()).or_insert(0.0);
            *e += k * c;
            if *e == 0.0 {
                terms.remove(m);
            }
        }
        Poly {
            terms,
            scale: self.scale.max(k.abs() * o.scale),
        }
    }

    /// `self * o`.
    pub fn mul(&self, o: &Poly) -> Poly {
        let mut terms: BTreeMap<Monomial, f64> = BTreeMap::new();
        for (ma, &ca) in &self.terms {
            for (mb, &cb) in &o.terms {
                let m = ma.mul(mb);
                *terms.entry(m).or_insert(0.0) += ca * cb;
            }
        }
        terms.retain(|_, c| *c != 0.0);
        Poly {
            terms,
            scale: self.scale * o.scale,
        }
    }

    /// `self * k`.
    pub fn scaled(&self, k: f64) -> Poly {
        if k == 0.0 {
            return Poly::constant(0.0);
        }
        Poly {
            terms: self.terms.iter().map(|(m, &c)| (m.clone(), c * k)).collect(),
            scale: self.scale * k.abs(),
        }
    }

    /// Rewrite `sin^2 q_k` as `1 - cos^2 q_k` until every `sin q_k` has exponent <= 1.
    fn reduce_trig(&self) -> Poly {
        let mut out = Poly {
            terms: BTreeMap::new(),
            scale: self.scale,
        };
        for (m, &c) in &self.terms {
            let mut base = Monomial::default();
            let mut extra = Poly::constant(1.0);
            for &(s, e) in &m.0 {
                match s {
                    Sym::Sin(k) if e >= 2 => {
                        if e % 2 == 1 {
                            base = base.mul(&Monomial(vec![(s, 1)]));
                        }
                        let one_minus_c2 = Poly::constant(1.0)
                            .add_scaled(&Poly::sym(Sym::Cos(k)).mul(&Poly::sym(Sym::Cos(k))), -1.0);
                        for _ in 0..e / 2 {
                            extra = extra.mul(&one_minus_c2);
                        }
                    }
                    _ => base = base.mul(&Monomial(vec![(s, e)])),
                }
            }
            let mut bp = Poly::constant(0.0);
            bp.terms.insert(base, c);
            let t = bp.mul(&extra);
            for (mm, cc) in t.terms {
                *out.terms.entry(mm).or_insert(0.0) += cc;
            }
        }
        out.terms.retain(|_, c| *c != 0.0);
        out
    }

    /// Does every coefficient of `self - o` vanish up to `rel_tol` times the
    /// scale of the two polynomials?
    pub fn approx_eq(&self, o: &Poly, rel_tol: f64) -> bool {
        let d = self.add_scaled(o, -1.0);
        let tol = rel_tol * self.scale.max(o.scale);
        d.terms.values().all(|c| c.abs() <= tol)
    }

    /// The largest exponent of each symbol over all monomials.
    pub fn max_exponents(&self) -> BTreeMap<Sym, u32> {
        let mut m = BTreeMap::new();
        for mono in self.terms.keys() {
            for &(s, e) in &mono.0 {
                let x = m.entry(s).or_insert(0);
                *x = (*x).max(e);
            }
        }
        m
    }
}

/// Options for [`ExprPool::expand`].
#[derive(Clone, Debug)]
pub struct ExpandOptions {
    /// Expand `sin`/`cos` of joint-angle combinations (see module docs).
    pub trig: bool,
    /// Parameters to fold as constants (`Some(value)` at the parameter's index).
    pub param_values: Vec<Option<f64>>,
    /// Error once a polynomial has more terms than this.
    pub max_terms: usize,
}

impl Default for ExpandOptions {
    fn default() -> Self {
        ExpandOptions {
            trig: true,
            param_values: Vec::new(),
            max_terms: 20_000,
        }
    }
}

/// An integer combination of joint angles plus a constant: `sum n_k q_k + c`.
fn linear_angle(pool: &ExprPool, e: ExprId) -> Option<(BTreeMap<u32, i64>, f64)> {
    match pool.node(e) {
        Node::Const(c) => Some((BTreeMap::new(), c)),
        Node::Q(k) => Some((BTreeMap::from([(k, 1)]), 0.0)),
        Node::Add(a, b) => {
            let (mut la, ca) = linear_angle(pool, a)?;
            let (lb, cb) = linear_angle(pool, b)?;
            for (k, n) in lb {
                *la.entry(k).or_insert(0) += n;
            }
            la.retain(|_, n| *n != 0);
            Some((la, ca + cb))
        }
        Node::Mul(a, b) => {
            let c = pool.as_const(a)?;
            let (lb, cb) = linear_angle(pool, b)?;
            let mut out = BTreeMap::new();
            for (k, n) in lb {
                let v = c * n as f64;
                if v.fract() != 0.0 || v.abs() > 64.0 {
                    return None;
                }
                out.insert(k, v as i64);
            }
            Some((out, c * cb))
        }
        _ => None,
    }
}

impl ExprPool {
    /// Expand `e` into a [`Poly`] (see the module docs for the symbols and
    /// the trigonometric canonical form).
    pub fn expand(&self, e: ExprId, opts: &ExpandOptions) -> Result<Poly, SymbolicError> {
        let order = self.reachable(&[e]);
        let mut memo: HashMap<ExprId, Poly> = HashMap::with_capacity(order.len());
        for id in order {
            let p = self.expand_node(id, &memo, opts)?;
            if p.terms.len() > opts.max_terms {
                return Err(SymbolicError::ExpansionTooLarge {
                    limit: opts.max_terms,
                });
            }
            memo.insert(id, p);
        }
        Ok(memo.remove(&e).unwrap_or_default())
    }

    fn expand_node(
        &self,
        id: ExprId,
        memo: &HashMap<ExprId, Poly>,
        opts: &ExpandOptions,
    ) -> Result<Poly, SymbolicError> {
        let g = |x: ExprId| memo.get(&x).cloned().unwrap_or_default();
        let opaque = || Poly::sym(Sym::Opaque(id));
        let reduce = |p: Poly| if opts.trig { p.reduce_trig() } else { p };
        Ok(match self.node(id) {
            Node::Const(c) => Poly::constant(c),
            Node::Param(i) => match opts.param_values.get(i as usize).copied().flatten() {
                Some(v) => Poly::constant(v),
                None => Poly::sym(Sym::Param(i)),
            },
            Node::Q(k) => Poly::sym(Sym::Q(k)),
            Node::Dq(k) => Poly::sym(Sym::Dq(k)),
            Node::Time => Poly::sym(Sym::Time),
            Node::Add(a, b) => g(a).add_scaled(&g(b), 1.0),
            Node::Mul(a, b) => reduce(g(a).mul(&g(b))),
            Node::Div(a, b) => match g(b).as_const() {
                Some(c) if c != 0.0 => g(a).scaled(1.0 / c),
                _ => opaque(),
            },
            Node::Powi(a, n) if n > 0 => {
                let base = g(a);
                let mut acc = Poly::constant(1.0);
                for _ in 0..n {
                    acc = reduce(acc.mul(&base));
                    if acc.terms.len() > opts.max_terms {
                        return Err(SymbolicError::ExpansionTooLarge {
                            limit: opts.max_terms,
                        });
                    }
                }
                acc
            }
            Node::Sin(a) | Node::Cos(a) if opts.trig => {
                let is_sin = matches!(self.node(id), Node::Sin(_));
                match linear_angle(self, a) {
                    Some((lin, c0)) => {
                        let (mut s, mut c) = (Poly::constant(c0.sin()), Poly::constant(c0.cos()));
                        for (&k, &n) in &lin {
                            let sign = if n < 0 { -1.0 } else { 1.0 };
                            let (sk, ck) = (Poly::sym(Sym::Sin(k)), Poly::sym(Sym::Cos(k)));
                            for _ in 0..n.unsigned_abs() {
                                // sin(x + s q) = sin x cos q + s cos x sin q
                                // cos(x + s q) = cos x cos q - s sin x sin q
                                let ns = s.mul(&ck).add_scaled(&c.mul(&sk), sign);
                                let nc = c.mul(&ck).add_scaled(&s.mul(&sk), -sign);
                                s = reduce(ns);
                                c = reduce(nc);
                            }
                        }
                        if is_sin {
                            s
                        } else {
                            c
                        }
                    }
                    None => opaque(),
                }
            }
            _ => opaque(),
        })
    }

    /// Are `a` and `b` equal as polynomials (trigonometric canonical form),
    /// coefficient-wise up to `rel_tol` of their scale? `Ok(false)` means
    /// "not proved equal", not "proved different" (opaque subterms and
    /// identities outside the canonical form are not recognised).
    pub fn poly_equal(&self, a: ExprId, b: ExprId, rel_tol: f64) -> Result<bool, SymbolicError> {
        if a == b {
            return Ok(true);
        }
        let opts = ExpandOptions::default();
        let pa = self.expand(a, &opts)?;
        let pb = self.expand(b, &opts)?;
        Ok(pa.approx_eq(&pb, rel_tol))
    }
}

impl ExprPool {
    /// Rebuild an expression from a polynomial (`Cos(k)` becomes `cos(q_k)`,
    /// opaque symbols their node). Coefficients with `|c| <= prune_rel *
    /// p.scale` are dropped (pass 0 to keep every term exactly).
    pub fn from_poly(&mut self, p: &Poly, prune_rel: f64) -> ExprId {
        let tol = prune_rel * p.scale;
        let mut terms = Vec::with_capacity(p.terms.len());
        for (m, &c) in &p.terms {
            if c.abs() <= tol {
                continue;
            }
            let mut f = self.constant(c);
            for &(s, e) in &m.0 {
                let base = match s {
                    Sym::Param(i) => self.param(i),
                    Sym::Cos(k) => {
                        let q = self.q(k);
                        self.cos(q)
                    }
                    Sym::Sin(k) => {
                        let q = self.q(k);
                        self.sin(q)
                    }
                    Sym::Q(k) => self.q(k),
                    Sym::Dq(k) => self.dq(k),
                    Sym::Time => self.time(),
                    Sym::Opaque(id) => id,
                };
                let pw = self.powi(base, e as i32);
                f = self.mul(f, pw);
            }
            terms.push(f);
        }
        self.sum(terms)
    }

    /// Canonical simplification by polynomial expansion (trigonometric
    /// canonical form, see the module docs): equal polynomials give the same
    /// node. `prune_rel` as in [`ExprPool::from_poly`].
    pub fn simplify(&mut self, e: ExprId, prune_rel: f64) -> Result<ExprId, SymbolicError> {
        let p = self.expand(e, &ExpandOptions::default())?;
        Ok(self.from_poly(&p, prune_rel))
    }
}
