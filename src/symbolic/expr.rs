//! The hash-consed expression DAG: [`ExprPool`], [`ExprId`], [`Node`], the
//! simplifying smart constructors, tree evaluation, substitution and
//! symbolic differentiation.

use std::collections::HashMap;
use std::fmt::Write as _;

use serde::Serialize;

use super::error::SymbolicError;

/// Handle of one node in an [`ExprPool`]. Cheap to copy and compare; two
/// structurally equal (after simplification) expressions built in the same
/// pool have the same id.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct ExprId(pub(crate) u32);

impl ExprId {
    /// The raw index of the node in its pool (creation order, so children
    /// always have smaller indices than their parents).
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// A free variable of an expression. Indices are 0-based; text renderings
/// show joints 1-based (`q1` is `Q(0)`), as the paper does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub enum Var {
    /// A model parameter (mass, length, ...), by index into the pool's name table.
    Param(u32),
    /// Joint angle `q_k`.
    Q(u32),
    /// Joint velocity `q'_k`.
    Dq(u32),
    /// Time `t`.
    Time,
}

/// One node of the DAG. Operands are ids of earlier nodes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Node {
    /// A real constant.
    Const(f64),
    /// A parameter leaf.
    Param(u32),
    /// A joint angle leaf.
    Q(u32),
    /// A joint velocity leaf.
    Dq(u32),
    /// The time leaf.
    Time,
    /// `a + b` (operands in canonical order).
    Add(ExprId, ExprId),
    /// `a * b` (operands in canonical order; a constant coefficient comes first).
    Mul(ExprId, ExprId),
    /// `a / b` (only when `b` is not a nonzero constant).
    Div(ExprId, ExprId),
    /// `a ^ n` for an integer `n`.
    Powi(ExprId, i32),
    /// `a ^ b` for a real exponent expression `b`.
    Powf(ExprId, ExprId),
    /// `sin a`.
    Sin(ExprId),
    /// `cos a`.
    Cos(ExprId),
    /// `sqrt a`.
    Sqrt(ExprId),
    /// `exp a`.
    Exp(ExprId),
    /// `ln a` (natural logarithm).
    Ln(ExprId),
    /// `|a|`; its derivative is `sign(a) a'`, 0 at the kink.
    Abs(ExprId),
    /// `sign a`: -1, 0 or 1 (0 at 0); its derivative is 0 everywhere.
    Sign(ExprId),
}

/// Hash key of a node: like [`Node`] but with constants as normalised bits
/// and the node they were folded from, if any ([`ExprPool::fold_origin`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Key {
    Const(u64, Option<u32>),
    Param(u32),
    Q(u32),
    Dq(u32),
    Time,
    Add(u32, u32),
    Mul(u32, u32),
    Div(u32, u32),
    Powi(u32, i32),
    Powf(u32, u32),
    Sin(u32),
    Cos(u32),
    Sqrt(u32),
    Exp(u32),
    Ln(u32),
    Abs(u32),
    Sign(u32),
}

fn const_bits(c: f64) -> u64 {
    if c == 0.0 {
        0.0f64.to_bits() // merge -0.0 with 0.0
    } else if c.is_nan() {
        f64::NAN.to_bits()
    } else {
        c.to_bits()
    }
}

fn key_of(n: &Node, origin: Option<ExprId>) -> Key {
    match *n {
        Node::Const(c) => Key::Const(const_bits(c), origin.map(|o| o.0)),
        Node::Param(i) => Key::Param(i),
        Node::Q(i) => Key::Q(i),
        Node::Dq(i) => Key::Dq(i),
        Node::Time => Key::Time,
        Node::Add(a, b) => Key::Add(a.0, b.0),
        Node::Mul(a, b) => Key::Mul(a.0, b.0),
        Node::Div(a, b) => Key::Div(a.0, b.0),
        Node::Powi(a, n) => Key::Powi(a.0, n),
        Node::Powf(a, b) => Key::Powf(a.0, b.0),
        Node::Sin(a) => Key::Sin(a.0),
        Node::Cos(a) => Key::Cos(a.0),
        Node::Sqrt(a) => Key::Sqrt(a.0),
        Node::Exp(a) => Key::Exp(a.0),
        Node::Ln(a) => Key::Ln(a.0),
        Node::Abs(a) => Key::Abs(a.0),
        Node::Sign(a) => Key::Sign(a.0),
    }
}

/// Values of the free variables for [`ExprPool::eval`].
#[derive(Clone, Copy, Debug, Default)]
pub struct Env<'a> {
    /// Parameter values, by parameter index.
    pub params: &'a [f64],
    /// Joint angles.
    pub q: &'a [f64],
    /// Joint velocities.
    pub dq: &'a [f64],
    /// Time.
    pub t: f64,
}

impl Env<'_> {
    /// The value of `v`, or an error when the environment does not bind it.
    pub fn get(&self, v: Var) -> Result<f64, SymbolicError> {
        let r = match v {
            Var::Param(i) => self.params.get(i as usize),
            Var::Q(i) => self.q.get(i as usize),
            Var::Dq(i) => self.dq.get(i as usize),
            Var::Time => return Ok(self.t),
        };
        r.copied().ok_or(SymbolicError::Unbound { var: v })
    }
}

/// Arena of hash-consed expression nodes plus the parameter name table.
///
/// All constructors simplify (see `docs/symbolic.md`): constants fold, `x+0`,
/// `x*1`, `x*0`, `--x` vanish, constant coefficients are pulled to the front
/// of products and merged, like terms `a*x + b*x` merge, `x^a * x^b` merge,
/// and commutative operands are sorted so that hash-consing finds `a+b == b+a`.
/// Nothing panics on a division by zero: `x / 0` stays a symbolic node.
#[derive(Clone, Debug, Default)]
pub struct ExprPool {
    nodes: Vec<Node>,
    map: HashMap<Key, ExprId>,
    param_names: Vec<String>,
    param_index: HashMap<String, u32>,
    /// While [`ExprPool::substitute_many`] rebuilds a node whose operands
    /// it changed, that node: the constants folded meanwhile are keyed by
    /// it as well as by their value, so that two routes to one value (such
    /// as `(a b) c` and `a (b c)` folding to the same bits for some
    /// values of `a`, `b`, `c` and not for others) stay two constants, and
    /// the structure of the result does not depend on such coincidences.
    fold_origin: Option<ExprId>,
}

impl ExprPool {
    /// An empty pool.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of nodes created so far.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// True when no node has been created.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The node behind `id`. Ids come from this pool; a foreign id yields
    /// the constant 0 rather than a panic.
    pub fn node(&self, id: ExprId) -> Node {
        self.nodes
            .get(id.index())
            .copied()
            .unwrap_or(Node::Const(0.0))
    }

    /// The constant value of `id`, if it is a constant node.
    pub fn as_const(&self, id: ExprId) -> Option<f64> {
        match self.node(id) {
            Node::Const(c) => Some(c),
            _ => None,
        }
    }

    fn intern(&mut self, n: Node) -> ExprId {
        let k = key_of(&n, self.fold_origin);
        if let Some(&id) = self.map.get(&k) {
            return id;
        }
        let id = ExprId(self.nodes.len() as u32);
        self.nodes.push(n);
        self.map.insert(k, id);
        id
    }

    // ----- parameter name table -------------------------------------------

    /// The parameter named `name`, registering it (with the next free index)
    /// on first use.
    pub fn param_named(&mut self, name: &str) -> ExprId {
        let idx = match self.param_index.get(name) {
            Some(&i) => i,
            None => {
                let i = self.param_names.len() as u32;
                self.param_names.push(name.to_string());
                self.param_index.insert(name.to_string(), i);
                i
            }
        };
        self.param(idx)
    }

    /// Index of the parameter named `name`, if registered.
    pub fn param_index(&self, name: &str) -> Option<u32> {
        self.param_index.get(name).copied()
    }

    /// Name of parameter `i` (`p{i}` when it was created by index only).
    pub fn param_name(&self, i: u32) -> String {
        self.param_names
            .get(i as usize)
            .cloned()
            .unwrap_or_else(|| format!("p{i}"))
    }

    /// Number of named parameters.
    pub fn n_named_params(&self) -> usize {
        self.param_names.len()
    }

    /// Display name of a variable (`m1`, `q2`, `dq1`, `t`; joints 1-based).
    pub fn var_name(&self, v: Var) -> String {
        match v {
            Var::Param(i) => self.param_name(i),
            Var::Q(k) => format!("q{}", k + 1),
            Var::Dq(k) => format!("dq{}", k + 1),
            Var::Time => "t".to_string(),
        }
    }

    // ----- leaves ----------------------------------------------------------

    /// A constant.
    pub fn constant(&mut self, c: f64) -> ExprId {
        self.intern(Node::Const(if c == 0.0 { 0.0 } else { c }))
    }

    /// Constant 0.
    pub fn zero(&mut self) -> ExprId {
        self.constant(0.0)
    }

    /// Constant 1.
    pub fn one(&mut self) -> ExprId {
        self.constant(1.0)
    }

    /// Parameter `i` (by index).
    pub fn param(&mut self, i: u32) -> ExprId {
        self.intern(Node::Param(i))
    }

    /// Joint angle `q_k` (0-based).
    pub fn q(&mut self, k: u32) -> ExprId {
        self.intern(Node::Q(k))
    }

    /// Joint velocity `q'_k` (0-based).
    pub fn dq(&mut self, k: u32) -> ExprId {
        self.intern(Node::Dq(k))
    }

    /// Time.
    pub fn time(&mut self) -> ExprId {
        self.intern(Node::Time)
    }

    /// The leaf for a variable.
    pub fn var(&mut self, v: Var) -> ExprId {
        match v {
            Var::Param(i) => self.param(i),
            Var::Q(k) => self.q(k),
            Var::Dq(k) => self.dq(k),
            Var::Time => self.time(),
        }
    }

    /// The variable behind a leaf node, if `id` is one.
    pub fn as_var(&self, id: ExprId) -> Option<Var> {
        match self.node(id) {
            Node::Param(i) => Some(Var::Param(i)),
            Node::Q(k) => Some(Var::Q(k)),
            Node::Dq(k) => Some(Var::Dq(k)),
            Node::Time => Some(Var::Time),
            _ => None,
        }
    }

    // ----- helpers for canonical forms ------------------------------------

    /// Split `e` into `(c, rest)` with `e = c * rest`; `rest = None` means `e = c`.
    fn split_coef(&self, e: ExprId) -> (f64, Option<ExprId>) {
        match self.node(e) {
            Node::Const(c) => (c, None),
            Node::Mul(a, b) => match self.node(a) {
                Node::Const(c) => (c, Some(b)),
                _ => (1.0, Some(e)),
            },
            _ => (1.0, Some(e)),
        }
    }

    fn split_pow(&self, e: ExprId) -> (ExprId, i32) {
        match self.node(e) {
            Node::Powi(b, n) => (b, n),
            _ => (e, 1),
        }
    }

    fn scale(&mut self, c: f64, rest: Option<ExprId>) -> ExprId {
        match rest {
            None => self.constant(c),
            Some(r) => {
                if c == 0.0 {
                    return self.zero();
                }
                if c == 1.0 {
                    return r;
                }
                let (c2, r2) = self.split_coef(r);
                if c2 != 1.0 {
                    return self.scale(c * c2, r2);
                }
                let k = self.constant(c);
                self.intern(Node::Mul(k, r))
            }
        }
    }

    // ----- arithmetic ------------------------------------------------------

    /// `a + b`, simplified.
    pub fn add(&mut self, a: ExprId, b: ExprId) -> ExprId {
        if let (Some(x), Some(y)) = (self.as_const(a), self.as_const(b)) {
            return self.constant(x + y);
        }
        if self.as_const(a) == Some(0.0) {
            return b;
        }
        if self.as_const(b) == Some(0.0) {
            return a;
        }
        let (ca, ra) = self.split_coef(a);
        let (cb, rb) = self.split_coef(b);
        if ra.is_some() && ra == rb {
            return self.scale(ca + cb, ra);
        }
        // constant first; c1 + (c2 + x) = (c1 + c2) + x
        let (a, b) = if self.as_const(b).is_some() {
            (b, a)
        } else {
            (a, b)
        };
        if let Some(c1) = self.as_const(a) {
            if let Node::Add(x, y) = self.node(b) {
                if let Some(c2) = self.as_const(x) {
                    let c = self.constant(c1 + c2);
                    return self.add(c, y);
                }
            }
            return self.intern(Node::Add(a, b));
        }
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.intern(Node::Add(a, b))
    }

    /// `a - b`, simplified.
    pub fn sub(&mut self, a: ExprId, b: ExprId) -> ExprId {
        let nb = self.neg(b);
        self.add(a, nb)
    }

    /// `-a` (represented as `(-1) * a`).
    pub fn neg(&mut self, a: ExprId) -> ExprId {
        let (c, r) = self.split_coef(a);
        self.scale(-c, r)
    }

    /// `a * b`, simplified.
    pub fn mul(&mut self, a: ExprId, b: ExprId) -> ExprId {
        let (ca, ra) = self.split_coef(a);
        let (cb, rb) = self.split_coef(b);
        let c = ca * cb;
        let core = match (ra, rb) {
            (None, None) => return self.constant(c),
            (Some(x), None) | (None, Some(x)) => x,
            (Some(x), Some(y)) => self.mul_core(x, y),
        };
        if c == 0.0 {
            return self.zero();
        }
        // distribute a number over a sum with a constant term:
        // c * (c1 + x) = c c1 + c x (numbers collect, as in c1 + (c2 + x))
        if c != 1.0 {
            if let Node::Add(p, x) = self.node(core) {
                if let Some(c1) = self.as_const(p) {
                    let k = self.constant(c * c1);
                    let cc = self.constant(c);
                    let cx = self.mul(cc, x);
                    return self.add(k, cx);
                }
            }
        }
        let (c2, r2) = self.split_coef(core);
        self.scale(c * c2, r2)
    }

    fn mul_core(&mut self, x: ExprId, y: ExprId) -> ExprId {
        let (bx, nx) = self.split_pow(x);
        let (by, ny) = self.split_pow(y);
        if bx == by {
            return self.powi(bx, nx.saturating_add(ny));
        }
        let (x, y) = if x <= y { (x, y) } else { (y, x) };
        self.intern(Node::Mul(x, y))
    }

    /// `a / b`, simplified. Division by a nonzero constant becomes a product;
    /// division by the constant zero stays symbolic (never panics).
    pub fn div(&mut self, a: ExprId, b: ExprId) -> ExprId {
        let (cb, rb) = self.split_coef(b);
        match rb {
            None => {
                if cb != 0.0 {
                    let (ca, ra) = self.split_coef(a);
                    return self.scale(ca / cb, ra);
                }
                self.intern(Node::Div(a, b))
            }
            Some(rb) => {
                let (ca, ra) = self.split_coef(a);
                if ca == 0.0 {
                    return self.zero();
                }
                let num = match ra {
                    None => self.one(),
                    Some(r) => r,
                };
                let q = self.intern(Node::Div(num, rb));
                self.scale(ca / cb, Some(q))
            }
        }
    }

    /// `a ^ n` for an integer exponent.
    pub fn powi(&mut self, a: ExprId, n: i32) -> ExprId {
        if n == 0 {
            return self.one();
        }
        if n == 1 {
            return a;
        }
        match self.node(a) {
            Node::Const(c) => {
                if c == 0.0 && n < 0 {
                    return self.intern(Node::Powi(a, n));
                }
                return self.constant(c.powi(n));
            }
            Node::Powi(b, m) => {
                if let Some(k) = m.checked_mul(n) {
                    return self.powi(b, k);
                }
            }
            Node::Mul(c, r) => {
                if let Some(cv) = self.as_const(c) {
                    if cv != 0.0 {
                        let k = self.constant(cv.powi(n));
                        let p = self.powi(r, n);
                        return self.mul(k, p);
                    }
                }
            }
            _ => {}
        }
        self.intern(Node::Powi(a, n))
    }

    /// `a ^ b` for a real exponent; integer constant exponents become [`Self::powi`].
    pub fn powf(&mut self, a: ExprId, b: ExprId) -> ExprId {
        if let Some(e) = self.as_const(b) {
            if e.fract() == 0.0 && e.abs() <= i32::MAX as f64 {
                return self.powi(a, e as i32);
            }
            if e == 0.5 {
                return self.sqrt(a);
            }
            if let Some(c) = self.as_const(a) {
                if c > 0.0 {
                    return self.constant(c.powf(e));
                }
            }
        }
        self.intern(Node::Powf(a, b))
    }

    /// `sin a`; `sin(-x) = -sin x`.
    pub fn sin(&mut self, a: ExprId) -> ExprId {
        let (c, r) = self.split_coef(a);
        match r {
            None => self.constant(crate::trig::sin(c)),
            Some(_) if c < 0.0 => {
                let pos = self.scale(-c, r);
                let s = self.intern(Node::Sin(pos));
                self.neg(s)
            }
            Some(_) => self.intern(Node::Sin(a)),
        }
    }

    /// `cos a`; `cos(-x) = cos x`.
    pub fn cos(&mut self, a: ExprId) -> ExprId {
        let (c, r) = self.split_coef(a);
        match r {
            None => self.constant(crate::trig::cos(c)),
            Some(_) if c < 0.0 => {
                let pos = self.scale(-c, r);
                self.intern(Node::Cos(pos))
            }
            Some(_) => self.intern(Node::Cos(a)),
        }
    }

    /// `sqrt a` (constant folding only for non-negative constants).
    pub fn sqrt(&mut self, a: ExprId) -> ExprId {
        match self.as_const(a) {
            Some(c) if c >= 0.0 => self.constant(c.sqrt()),
            _ => self.intern(Node::Sqrt(a)),
        }
    }

    /// `exp a`.
    pub fn exp(&mut self, a: ExprId) -> ExprId {
        match self.as_const(a) {
            Some(c) => self.constant(c.exp()),
            None => match self.node(a) {
                Node::Ln(x) => x,
                _ => self.intern(Node::Exp(a)),
            },
        }
    }

    /// `ln a` (constant folding only for positive constants).
    pub fn ln(&mut self, a: ExprId) -> ExprId {
        match self.as_const(a) {
            Some(c) if c > 0.0 => self.constant(c.ln()),
            _ => match self.node(a) {
                Node::Exp(x) => x,
                _ => self.intern(Node::Ln(a)),
            },
        }
    }

    /// `|a|`; `|c x| = |c| |x|` and `||x|| = |x|`.
    pub fn abs(&mut self, a: ExprId) -> ExprId {
        let (c, r) = self.split_coef(a);
        match r {
            None => self.constant(c.abs()),
            Some(x) => {
                let abs_x = match self.node(x) {
                    Node::Abs(_) => x,
                    _ => self.intern(Node::Abs(x)),
                };
                self.scale(c.abs(), Some(abs_x))
            }
        }
    }

    /// `sign a` (-1, 0 or 1; see [`sign`]).
    pub fn sign(&mut self, a: ExprId) -> ExprId {
        match self.as_const(a) {
            Some(c) => self.constant(sign(c)),
            None => self.intern(Node::Sign(a)),
        }
    }

    /// Sum of many terms (0 for none).
    pub fn sum<I: IntoIterator<Item = ExprId>>(&mut self, terms: I) -> ExprId {
        let mut acc = self.zero();
        for t in terms {
            acc = self.add(acc, t);
        }
        acc
    }

    /// Product of many factors (1 for none).
    pub fn product<I: IntoIterator<Item = ExprId>>(&mut self, factors: I) -> ExprId {
        let mut acc = self.one();
        for f in factors {
            acc = self.mul(acc, f);
        }
        acc
    }

    // ----- structure -------------------------------------------------------

    /// Operands of a node, in order.
    pub fn children(&self, id: ExprId) -> Vec<ExprId> {
        match self.node(id) {
            Node::Const(_) | Node::Param(_) | Node::Q(_) | Node::Dq(_) | Node::Time => vec![],
            Node::Add(a, b) | Node::Mul(a, b) | Node::Div(a, b) | Node::Powf(a, b) => vec![a, b],
            Node::Powi(a, _)
            | Node::Sin(a)
            | Node::Cos(a)
            | Node::Sqrt(a)
            | Node::Exp(a)
            | Node::Ln(a)
            | Node::Abs(a)
            | Node::Sign(a) => vec![a],
        }
    }

    /// All nodes reachable from `roots`, in ascending id order (a
    /// topological order: children before parents).
    pub fn reachable(&self, roots: &[ExprId]) -> Vec<ExprId> {
        let mut seen = vec![false; self.nodes.len()];
        let mut stack: Vec<ExprId> = roots
            .iter()
            .copied()
            .filter(|r| r.index() < self.nodes.len())
            .collect();
        while let Some(e) = stack.pop() {
            if seen[e.index()] {
                continue;
            }
            seen[e.index()] = true;
            stack.extend(self.children(e));
        }
        seen.iter()
            .enumerate()
            .filter(|(_, &s)| s)
            .map(|(i, _)| ExprId(i as u32))
            .collect()
    }

    /// The free variables of `e`, sorted.
    pub fn free_vars(&self, e: ExprId) -> Vec<Var> {
        let mut v: Vec<Var> = self
            .reachable(&[e])
            .into_iter()
            .filter_map(|n| self.as_var(n))
            .collect();
        v.sort();
        v
    }

    /// Does `e` depend on `v`?
    pub fn depends_on(&self, e: ExprId, v: Var) -> bool {
        self.free_vars(e).contains(&v)
    }

    // ----- evaluation ------------------------------------------------------

    /// Evaluate `e` at `env` (IEEE semantics: `1/0` is `inf`, `sqrt(-1)` is NaN).
    /// Errors only when a variable is not bound by `env`.
    pub fn eval(&self, e: ExprId, env: &Env<'_>) -> Result<f64, SymbolicError> {
        let order = self.reachable(&[e]);
        let mut vals: HashMap<ExprId, f64> = HashMap::with_capacity(order.len());
        for id in order {
            let g = |x: ExprId| vals.get(&x).copied().unwrap_or(f64::NAN);
            let v = match self.node(id) {
                Node::Const(c) => c,
                Node::Param(i) => env.get(Var::Param(i))?,
                Node::Q(i) => env.get(Var::Q(i))?,
                Node::Dq(i) => env.get(Var::Dq(i))?,
                Node::Time => env.t,
                Node::Add(a, b) => g(a) + g(b),
                Node::Mul(a, b) => g(a) * g(b),
                Node::Div(a, b) => g(a) / g(b),
                Node::Powi(a, n) => g(a).powi(n),
                Node::Powf(a, b) => g(a).powf(g(b)),
                Node::Sin(a) => crate::trig::sin(g(a)),
                Node::Cos(a) => crate::trig::cos(g(a)),
                Node::Sqrt(a) => g(a).sqrt(),
                Node::Exp(a) => g(a).exp(),
                Node::Ln(a) => g(a).ln(),
                Node::Abs(a) => g(a).abs(),
                Node::Sign(a) => sign(g(a)),
            };
            vals.insert(id, v);
        }
        Ok(vals.get(&e).copied().unwrap_or(f64::NAN))
    }

    // ----- substitution and differentiation -------------------------------

    /// Replace variables by expressions (`map` returns `None` to keep a
    /// variable), rebuilding with simplification.
    pub fn substitute(&mut self, e: ExprId, map: &dyn Fn(Var) -> Option<ExprId>) -> ExprId {
        self.substitute_many(&[e], map)[0]
    }

    /// [`Self::substitute`] for many roots in one walk of their shared DAG.
    pub fn substitute_many(
        &mut self,
        roots: &[ExprId],
        map: &dyn Fn(Var) -> Option<ExprId>,
    ) -> Vec<ExprId> {
        let order = self.reachable(roots);
        let mut memo: HashMap<ExprId, ExprId> = HashMap::with_capacity(order.len());
        for id in order {
            let m = |x: ExprId, memo: &HashMap<ExprId, ExprId>| memo.get(&x).copied().unwrap_or(x);
            let rebuilt = self.children(id).into_iter().any(|c| m(c, &memo) != c);
            self.fold_origin = rebuilt.then_some(id);
            let new = match self.node(id) {
                Node::Const(_) => id,
                Node::Param(_) | Node::Q(_) | Node::Dq(_) | Node::Time => {
                    match self.as_var(id).and_then(map) {
                        Some(r) => r,
                        None => id,
                    }
                }
                Node::Add(a, b) => self.add(m(a, &memo), m(b, &memo)),
                Node::Mul(a, b) => self.mul(m(a, &memo), m(b, &memo)),
                Node::Div(a, b) => self.div(m(a, &memo), m(b, &memo)),
                Node::Powi(a, n) => self.powi(m(a, &memo), n),
                Node::Powf(a, b) => self.powf(m(a, &memo), m(b, &memo)),
                Node::Sin(a) => self.sin(m(a, &memo)),
                Node::Cos(a) => self.cos(m(a, &memo)),
                Node::Sqrt(a) => self.sqrt(m(a, &memo)),
                Node::Exp(a) => self.exp(m(a, &memo)),
                Node::Ln(a) => self.ln(m(a, &memo)),
                Node::Abs(a) => self.abs(m(a, &memo)),
                Node::Sign(a) => self.sign(m(a, &memo)),
            };
            memo.insert(id, new);
        }
        self.fold_origin = None;
        roots
            .iter()
            .map(|e| memo.get(e).copied().unwrap_or(*e))
            .collect()
    }

    /// Bind parameters to constant values (`values[i]` is `Some(v)` to fold
    /// parameter `i`); the result simplifies with the constants folded.
    pub fn bind_params(&mut self, e: ExprId, values: &[Option<f64>]) -> ExprId {
        self.bind_params_many(&[e], values)[0]
    }

    /// [`Self::bind_params`] for many roots in one walk.
    pub fn bind_params_many(&mut self, roots: &[ExprId], values: &[Option<f64>]) -> Vec<ExprId> {
        let consts: Vec<Option<ExprId>> =
            values.iter().map(|v| v.map(|c| self.constant(c))).collect();
        self.substitute_many(roots, &|v| match v {
            Var::Param(i) => consts.get(i as usize).copied().flatten(),
            _ => None,
        })
    }

    /// Symbolic derivative `d e / d var`.
    pub fn diff(&mut self, e: ExprId, var: Var) -> ExprId {
        self.diff_many(&[e], var)[0]
    }

    /// [`Self::diff`] of many roots in one walk of their shared DAG.
    pub fn diff_many(&mut self, roots: &[ExprId], var: Var) -> Vec<ExprId> {
        let order = self.reachable(roots);
        let mut d: HashMap<ExprId, ExprId> = HashMap::with_capacity(order.len());
        let zero = self.zero();
        let one = self.one();
        for id in order {
            let g = |x: ExprId, d: &HashMap<ExprId, ExprId>| d.get(&x).copied().unwrap_or(zero);
            let r = match self.node(id) {
                Node::Const(_) => zero,
                Node::Param(_) | Node::Q(_) | Node::Dq(_) | Node::Time => {
                    if self.as_var(id) == Some(var) {
                        one
                    } else {
                        zero
                    }
                }
                Node::Add(a, b) => self.add(g(a, &d), g(b, &d)),
                Node::Mul(a, b) => {
                    let (da, db) = (g(a, &d), g(b, &d));
                    let t1 = self.mul(da, b);
                    let t2 = self.mul(a, db);
                    self.add(t1, t2)
                }
                Node::Div(a, b) => {
                    // (a' b - a b') / b^2
                    let (da, db) = (g(a, &d), g(b, &d));
                    let t1 = self.div(da, b);
                    let ab = self.mul(a, db);
                    let b2 = self.powi(b, 2);
                    let t2 = self.div(ab, b2);
                    self.sub(t1, t2)
                }
                Node::Powi(a, n) => {
                    let da = g(a, &d);
                    let p = self.powi(a, n.saturating_sub(1));
                    let k = self.constant(n as f64);
                    let kp = self.mul(k, p);
                    self.mul(kp, da)
                }
                Node::Powf(a, b) if self.as_const(b).is_some() => {
                    // d(a^k) = k a^(k-1) a' for a constant k: finite at
                    // a = 0 when k >= 1, where the general form is 0 * inf.
                    let k = self.as_const(b).unwrap_or(1.0);
                    let km1 = self.constant(k - 1.0);
                    let p = self.powf(a, km1);
                    let kp = self.scale(k, Some(p));
                    self.mul(kp, g(a, &d))
                }
                Node::Powf(a, b) => {
                    // d(a^b) = a^b (b' ln a + b a'/a)
                    let (da, db) = (g(a, &d), g(b, &d));
                    let lna = self.ln(a);
                    let t1 = self.mul(db, lna);
                    let bda = self.mul(b, da);
                    let t2 = self.div(bda, a);
                    let s = self.add(t1, t2);
                    self.mul(id, s)
                }
                Node::Sin(a) => {
                    let c = self.cos(a);
                    self.mul(c, g(a, &d))
                }
                Node::Cos(a) => {
                    let s = self.sin(a);
                    let ns = self.neg(s);
                    self.mul(ns, g(a, &d))
                }
                Node::Sqrt(a) => {
                    let two = self.constant(2.0);
                    let den = self.mul(two, id);
                    self.div(g(a, &d), den)
                }
                Node::Exp(a) => self.mul(id, g(a, &d)),
                Node::Ln(a) => self.div(g(a, &d), a),
                // One-sided derivatives differ at the kink; 0 there (the
                // mean of the two), so that a reference such as
                // `abs(t / 1 s - 0.5)` has a defined velocity at t = 0.5 s.
                Node::Abs(a) => {
                    let s = self.sign(a);
                    self.mul(s, g(a, &d))
                }
                // A step: 0 away from 0, and defined as 0 at 0 too.
                Node::Sign(_) => zero,
            };
            d.insert(id, r);
        }
        roots
            .iter()
            .map(|e| d.get(e).copied().unwrap_or(zero))
            .collect()
    }

    // ----- rendering -------------------------------------------------------

    /// Infix rendering of `e` (deterministic; joints 1-based).
    pub fn display(&self, e: ExprId) -> String {
        let mut s = String::new();
        self.fmt_expr(e, 0, &mut s);
        s
    }

    fn fmt_expr(&self, e: ExprId, prec: u8, out: &mut String) {
        crate::stack::guarded(|| self.fmt_expr_unguarded(e, prec, out))
    }

    fn fmt_expr_unguarded(&self, e: ExprId, prec: u8, out: &mut String) {
        // precedence: 1 = sum, 2 = product, 3 = power/unary
        let my = match self.node(e) {
            Node::Add(..) => 1,
            Node::Mul(..) | Node::Div(..) => 2,
            Node::Powi(..) | Node::Powf(..) => 3,
            Node::Const(c) if c < 0.0 => 1,
            _ => 4,
        };
        let paren = my < prec;
        if paren {
            out.push('(');
        }
        match self.node(e) {
            Node::Const(c) => {
                let _ = write!(out, "{c}");
            }
            Node::Param(_) | Node::Q(_) | Node::Dq(_) | Node::Time => {
                if let Some(v) = self.as_var(e) {
                    out.push_str(&self.var_name(v));
                }
            }
            Node::Add(a, b) => {
                self.fmt_expr(a, 1, out);
                let (c, r) = self.split_coef(b);
                if c < 0.0 {
                    out.push_str(" - ");
                    match r {
                        Some(r) if c == -1.0 => self.fmt_expr(r, 2, out),
                        Some(r) => {
                            let _ = write!(out, "{}*", -c);
                            self.fmt_expr(r, 3, out);
                        }
                        None => {
                            let _ = write!(out, "{}", -c);
                        }
                    }
                } else {
                    out.push_str(" + ");
                    self.fmt_expr(b, 1, out);
                }
            }
            Node::Mul(a, b) => {
                if self.as_const(a) == Some(-1.0) {
                    out.push('-');
                    self.fmt_expr(b, 3, out);
                } else {
                    self.fmt_expr(a, 2, out);
                    out.push('*');
                    self.fmt_expr(b, 3, out);
                }
            }
            Node::Div(a, b) => {
                self.fmt_expr(a, 2, out);
                out.push('/');
                self.fmt_expr(b, 3, out);
            }
            Node::Powi(a, n) => {
                self.fmt_expr(a, 4, out);
                let _ = write!(out, "^{n}");
            }
            Node::Powf(a, b) => {
                self.fmt_expr(a, 4, out);
                out.push('^');
                self.fmt_expr(b, 4, out);
            }
            Node::Sin(a) => self.fmt_call("sin", a, out),
            Node::Cos(a) => self.fmt_call("cos", a, out),
            Node::Sqrt(a) => self.fmt_call("sqrt", a, out),
            Node::Exp(a) => self.fmt_call("exp", a, out),
            Node::Ln(a) => self.fmt_call("ln", a, out),
            Node::Abs(a) => self.fmt_call("abs", a, out),
            Node::Sign(a) => self.fmt_call("sign", a, out),
        }
        if paren {
            out.push(')');
        }
    }

    fn fmt_call(&self, f: &str, a: ExprId, out: &mut String) {
        out.push_str(f);
        out.push('(');
        self.fmt_expr(a, 0, out);
        out.push(')');
    }
}

/// The sign of `x`: -1, 0 or 1, with `sign(0) = sign(-0) = 0` (unlike
/// [`f64::signum`]) and NaN for NaN.
pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        x * 0.0
    }
}
