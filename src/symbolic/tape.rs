//! Compilation of output expressions to a flat register [`Tape`], the
//! simulator's hot loop: every shared subexpression computed once
//! (hash-consing already merged them), `sin`/`cos` of the same argument
//! fused into one `sin_cos`, products used once by a sum fused into a
//! multiply-add, registers reused after their last use, and no allocation
//! per evaluation.
//!
//! The instructions are scheduled by level (a node's level is one more than
//! its deepest operand's), so that neighbouring instructions are
//! independent and the processor overlaps them. Sums and products are
//! executed as one uniform operation `r[d] = r[a] * r[b] + r[c]` (a sum
//! multiplies by a register holding 1, a product adds a register holding
//! −0, both exact), in runs without a branch per instruction: an
//! interpreter that dispatches on every instruction spends most of its time
//! in mispredicted jumps, not in arithmetic.
//!
//! A tape is its program (instructions, registers, outputs: shared through
//! an `Arc`) and its constants' values. Tapes of one model with other
//! parameter values usually run the same program with other constants:
//! [`SharedPrograms`] lets them hold one copy of it, so that a network of
//! thousands of robots keeps one program in the caches instead of one per
//! robot.
//!
//! Sines and cosines are `crate::trig`'s (the `libm` crate's, the same bits
//! on every platform, in a lane as alone).

use std::collections::{HashMap, HashSet};
use std::sync::Arc;

use super::error::SymbolicError;
use super::expr::{ExprId, ExprPool, Node, Var};
use crate::trig;

/// One tape instruction; operands and destinations are register indices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Instr {
    /// `r[d] = r[a] + r[b]`
    Add(u32, u32, u32),
    /// `r[d] = r[a] * r[b]`
    Mul(u32, u32, u32),
    /// `r[d] = r[a] * r[b] + r[c]` (two roundings, same as the tree)
    MulAdd(u32, u32, u32, u32),
    /// `r[d] = r[a] * r[b] + r[c] * r[e]` (three roundings, same as the tree)
    MulMulAdd(u32, u32, u32, u32, u32),
    /// `r[d] = r[a] / r[b]`
    Div(u32, u32, u32),
    /// `r[d] = r[a] * r[a]`
    Square(u32, u32),
    /// `r[d] = r[a] ^ n`
    Powi(u32, u32, i32),
    /// `r[d] = r[a] ^ r[b]`
    Powf(u32, u32, u32),
    /// `r[d] = sin r[a]`
    Sin(u32, u32),
    /// `r[d] = cos r[a]`
    Cos(u32, u32),
    /// `(r[s], r[c]) = sin_cos r[a]`
    SinCos(u32, u32, u32),
    /// `r[d] = sqrt r[a]`
    Sqrt(u32, u32),
    /// `r[d] = exp r[a]`
    Exp(u32, u32),
    /// `r[d] = ln r[a]`
    Ln(u32, u32),
    /// `r[d] = |r[a]|`
    Abs(u32, u32),
    /// `r[d] = sign r[a]` (0 at 0)
    Sign(u32, u32),
}

/// A compiled evaluation tape for a list of outputs.
///
/// Register layout: `0..n_inputs` hold the inputs (copied in per call),
/// then the constants (written once by [`Tape::scratch`]), then temporaries.
#[derive(Clone, Debug)]
pub struct Tape {
    program: Arc<Program>,
    /// The constants `(register, value)`, in the order of
    /// `program.const_registers`.
    consts: Vec<(u32, f64)>,
}

/// What a tape executes, without its constants' values: equal programs
/// compute the same operations on the same registers (see
/// [`SharedPrograms`]).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
struct Program {
    inputs: Vec<Var>,
    /// The registers the constants are written to.
    const_registers: Vec<u32>,
    instrs: Vec<Instr>,
    /// `instrs` as executed: runs of uniform multiply-adds and the other
    /// instructions one by one.
    steps: Vec<Step>,
    /// The operands `[d, a, b, c, e]` of every uniform `r[d] = r[a] r[b] +
    /// r[c] r[e]`, in order.
    fmas: Vec<[u32; 5]>,
    outputs: Vec<u32>,
    n_regs: usize,
}

/// One step of a tape's execution.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Step {
    /// `r[d] = r[a] * r[b] + r[c] * r[e]` for each `[d, a, b, c, e]` of
    /// `fmas[start..end]`.
    Fmas(u32, u32),
    /// An instruction other than a sum or product.
    Other(Instr),
}

/// Register file for one [`Tape`]; create with [`Tape::scratch`] and reuse.
#[derive(Clone, Debug)]
pub struct TapeScratch {
    regs: Vec<f64>,
}

impl Tape {
    /// Compile `outputs`, reading the variables `inputs` (in that order) from
    /// the input slice of [`Tape::eval`]. Errors if an output uses a variable
    /// not in `inputs` (bind parameters with [`ExprPool::bind_params`] first
    /// to fold them as constants).
    pub fn compile(
        pool: &ExprPool,
        outputs: &[ExprId],
        inputs: &[Var],
    ) -> Result<Tape, SymbolicError> {
        let order = pool.reachable(outputs);
        let fusion = Fusion::find(pool, &order, outputs);
        let pairs = SinCosPairs::find(pool, &order);
        let (mut regs, mut consts) = Registers::with_leaves(pool, &order, inputs)?;
        // the uniform multiply-add's neutral operands
        let (one, minus_zero) = (regs.next, regs.next + 1);
        consts.push((one, 1.0));
        consts.push((minus_zero, -0.0));
        regs.next += 2;
        regs.permanent = regs.next;
        let units = schedule(pool, &order, &fusion, &pairs);
        let last_use = last_uses(&units, outputs);
        let mut instrs = Vec::with_capacity(units.len());
        for (i, unit) in units.iter().enumerate() {
            let ops: Vec<u32> = unit.operands.iter().map(|&c| regs.of(c)).collect();
            // release operands whose last use is here (before allocating dst)
            for &c in &unit.operands {
                regs.release_after(c, i, &last_use);
            }
            match unit.cos {
                Some(c) => {
                    let (rs, rc) = (regs.alloc(), regs.alloc());
                    instrs.push(Instr::SinCos(rs, rc, ops[0]));
                    regs.assign(unit.node, rs);
                    regs.assign(c, rc);
                }
                None => {
                    let d = regs.alloc();
                    if let Some(ins) = instruction(pool.node(unit.node), d, &ops) {
                        instrs.push(ins);
                        regs.assign(unit.node, d);
                    }
                }
            }
        }
        let (steps, fmas) = uniform(&instrs, one, minus_zero);
        let program = Program {
            inputs: inputs.to_vec(),
            const_registers: consts.iter().map(|&(r, _)| r).collect(),
            instrs,
            steps,
            fmas,
            outputs: outputs.iter().map(|&o| regs.of(o)).collect(),
            n_regs: regs.next as usize,
        };
        Ok(Tape {
            program: Arc::new(program),
            consts,
        })
    }

    /// Whether `self` and `other` run one shared program (after
    /// [`SharedPrograms::share`]).
    pub fn shares_program_with(&self, other: &Tape) -> bool {
        Arc::ptr_eq(&self.program, &other.program)
    }

    /// An identity of this tape's program: equal for tapes that share
    /// it ([`Tape::shares_program_with`]), distinct otherwise while both
    /// are alive.
    pub fn program_identity(&self) -> usize {
        Arc::as_ptr(&self.program) as usize
    }

    /// A register file with the constants preloaded.
    pub fn scratch(&self) -> TapeScratch {
        TapeScratch {
            regs: self.registers(),
        }
    }

    /// A bare register file with the constants preloaded, for
    /// [`Tape::run_in`] (a caller that keeps it in its own work area).
    pub fn registers(&self) -> Vec<f64> {
        let mut regs = vec![0.0; self.register_file_len()];
        for &(r, c) in &self.consts {
            regs[r as usize] = c;
        }
        regs
    }

    /// The register of each output, in output order: after
    /// [`Tape::run_in`], output `k` is `regs[output_registers()[k]]`.
    pub fn output_registers(&self) -> &[u32] {
        &self.program.outputs
    }

    /// Runs the instructions in `regs`, a register file from
    /// [`Tape::registers`] of this tape whose first [`Tape::n_inputs`]
    /// registers the caller has set to the inputs; the outputs are then at
    /// [`Tape::output_registers`]. No allocation, no copy; an error only if
    /// `regs` is too small.
    #[inline]
    pub fn run_in(&self, regs: &mut [f64]) -> Result<(), SymbolicError> {
        if regs.len() < self.program.n_regs {
            return Err(SymbolicError::TapeShape {
                what: "scratch",
                expected: self.program.n_regs,
                found: regs.len(),
            });
        }
        macro_rules! fixed {
            ($($n:literal)*) => {
                match regs.len() {
                    $($n => {
                        if let Ok(regs) = <&mut [f64; $n]>::try_from(&mut *regs) {
                            run_masked(&self.program.steps, &self.program.fmas, regs);
                        }
                    })*
                    _ => run_checked(&self.program.steps, &self.program.fmas, regs),
                }
            };
        }
        fixed!(64 128 256 512 1024 2048 4096 8192 16384 32768 65536);
        Ok(())
    }

    /// [`Tape::run_in`] for `L` evaluations at once, lane `l` of every
    /// register being evaluation `l` (lane `l` of the register file is a
    /// [`Tape::registers`] of a tape sharing this one's program, with its
    /// inputs set): each lane gets exactly the operations, in
    /// the order, of its own [`Tape::run_in`] (a sine or cosine is
    /// `crate::trig`'s, the same bits in a lane as alone), so its values are
    /// the same bit for bit;
    /// the interpreter's dispatch and index loads are shared by the lanes.
    #[inline]
    pub fn run_lanes_in<const L: usize>(&self, regs: &mut [[f64; L]]) -> Result<(), SymbolicError> {
        self.run_first_lanes_in::<L, L>(regs)
    }

    /// [`Tape::run_lanes_in`] over the first `W` of the `L` lanes only (`W`
    /// at most `L`): each of them gets exactly the operations of its own
    /// [`Tape::run_in`], as there; the lanes from `W` on are neither
    /// computed nor written (a caller with fewer evaluations than lanes
    /// pays no arithmetic or trigonometry for the spare ones).
    #[inline]
    pub fn run_first_lanes_in<const W: usize, const L: usize>(
        &self,
        regs: &mut [[f64; L]],
    ) -> Result<(), SymbolicError> {
        const { assert!(W <= L) };
        if regs.len() < self.program.n_regs {
            return Err(SymbolicError::TapeShape {
                what: "lane scratch",
                expected: self.program.n_regs,
                found: regs.len(),
            });
        }
        macro_rules! fixed {
            ($($n:literal)*) => {
                match regs.len() {
                    $($n => {
                        if let Ok(regs) = <&mut [[f64; L]; $n]>::try_from(&mut *regs) {
                            run_lanes_masked::<W, $n, L>(&self.program.steps, &self.program.fmas, regs);
                        }
                    })*
                    _ => run_lanes_checked::<W, L>(&self.program.steps, &self.program.fmas, regs),
                }
            };
        }
        fixed!(64 128 256 512 1024 2048 4096 8192 16384 32768 65536);
        Ok(())
    }

    /// The input variables, in input-slice order.
    pub fn inputs(&self) -> &[Var] {
        &self.program.inputs
    }

    /// Number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.program.inputs.len()
    }

    /// Number of outputs.
    pub fn n_outputs(&self) -> usize {
        self.program.outputs.len()
    }

    /// Number of instructions (operations per evaluation).
    pub fn n_instructions(&self) -> usize {
        self.program.instrs.len()
    }

    /// The registers holding the constants (written once by
    /// [`Tape::registers`], read-only while the tape runs): those after the
    /// inputs, see [`Tape`]'s layout. A caller that keeps several register
    /// files of one program can keep only these per file and run in one
    /// shared file (`crate::models`' lane evaluation does).
    pub fn constant_registers(&self) -> std::ops::Range<usize> {
        let start = self.program.inputs.len();
        start..start + self.consts.len()
    }

    /// The length of the register files of [`Tape::registers`]: the
    /// registers rounded up to a power of two (at least 64), the lengths
    /// [`Tape::run_in`] and [`Tape::run_lanes_in`] run without bounds
    /// checks.
    pub fn register_file_len(&self) -> usize {
        self.program.n_regs.max(64).next_power_of_two()
    }

    /// Number of registers (inputs + constants + temporaries).
    pub fn n_registers(&self) -> usize {
        self.program.n_regs
    }

    /// The instructions in execution order (for inspection and tests).
    pub fn instructions(&self) -> &[Instr] {
        &self.program.instrs
    }

    /// Evaluate all outputs. `inputs.len() == n_inputs()`, `outputs.len() ==
    /// n_outputs()` and `scratch` from [`Tape::scratch`] of this tape, else an
    /// error; no allocation.
    #[inline]
    pub fn eval(
        &self,
        inputs: &[f64],
        scratch: &mut TapeScratch,
        outputs: &mut [f64],
    ) -> Result<(), SymbolicError> {
        if inputs.len() != self.program.inputs.len() {
            return Err(SymbolicError::TapeShape {
                what: "inputs",
                expected: self.program.inputs.len(),
                found: inputs.len(),
            });
        }
        if outputs.len() != self.program.outputs.len() {
            return Err(SymbolicError::TapeShape {
                what: "outputs",
                expected: self.program.outputs.len(),
                found: outputs.len(),
            });
        }
        let r = &mut scratch.regs[..];
        if r.len() < self.program.n_regs {
            return Err(SymbolicError::TapeShape {
                what: "scratch",
                expected: self.program.n_regs,
                found: r.len(),
            });
        }
        r[..inputs.len()].copy_from_slice(inputs);
        self.run_in(r)?;
        for (o, &reg) in outputs.iter_mut().zip(&self.program.outputs) {
            *o = r[reg as usize];
        }
        Ok(())
    }
}

/// Tapes sharing their programs: a tape whose program (instructions,
/// registers, outputs) equals one seen before runs that one, and only its
/// constants stay its own. Evaluation is unchanged (the same operations on
/// the same registers); memory and cache footprint shrink from one program
/// per tape to one per distinct program.
#[derive(Debug, Default)]
pub struct SharedPrograms {
    programs: HashSet<Arc<Program>>,
}

impl SharedPrograms {
    /// Makes `tape` run the program of an earlier tape with an equal one,
    /// or records its program for the tapes that follow.
    pub fn share(&mut self, tape: &mut Tape) {
        match self.programs.get(&*tape.program) {
            Some(program) => tape.program = Arc::clone(program),
            None => {
                self.programs.insert(Arc::clone(&tape.program));
            }
        }
    }

    /// Number of distinct programs seen.
    pub fn len(&self) -> usize {
        self.programs.len()
    }

    /// Whether no program has been seen.
    pub fn is_empty(&self) -> bool {
        self.programs.is_empty()
    }
}

/// The instruction computing `node` into `d` from its operands' registers
/// (three for a fused multiply-add); `None` for a leaf.
fn instruction(node: Node, d: u32, ops: &[u32]) -> Option<Instr> {
    Some(match node {
        Node::Add(..) if ops.len() == 4 => Instr::MulMulAdd(d, ops[0], ops[1], ops[2], ops[3]),
        Node::Add(..) if ops.len() == 3 => Instr::MulAdd(d, ops[0], ops[1], ops[2]),
        Node::Add(..) => Instr::Add(d, ops[0], ops[1]),
        Node::Mul(..) => Instr::Mul(d, ops[0], ops[1]),
        Node::Div(..) => Instr::Div(d, ops[0], ops[1]),
        Node::Powi(_, 2) => Instr::Square(d, ops[0]),
        Node::Powi(_, n) => Instr::Powi(d, ops[0], n),
        Node::Powf(..) => Instr::Powf(d, ops[0], ops[1]),
        Node::Sin(_) => Instr::Sin(d, ops[0]),
        Node::Cos(_) => Instr::Cos(d, ops[0]),
        Node::Sqrt(_) => Instr::Sqrt(d, ops[0]),
        Node::Exp(_) => Instr::Exp(d, ops[0]),
        Node::Ln(_) => Instr::Ln(d, ops[0]),
        Node::Abs(_) => Instr::Abs(d, ops[0]),
        Node::Sign(_) => Instr::Sign(d, ops[0]),
        Node::Const(_) | Node::Param(_) | Node::Q(_) | Node::Dq(_) | Node::Time => return None,
    })
}

/// Products fused into multiply-adds: a product (not an output) whose
/// every use is a sum becomes part of each of those sums' instructions
/// (`x y + z` or, when both operands are such products, `x y + z w`): fewer
/// instructions, no temporary, and each product is rounded as before, so
/// the value is the same.
struct Fusion {
    /// The fused products (they get no instruction of their own).
    fused: HashSet<ExprId>,
    /// Each fusing sum's operands: `[x, y, other]` for `x * y + other`,
    /// `[x, y, z, w]` for `x * y + z * w`.
    fma: HashMap<ExprId, Vec<ExprId>>,
}

impl Fusion {
    fn find(pool: &ExprPool, order: &[ExprId], outputs: &[ExprId]) -> Fusion {
        let mut users: HashMap<ExprId, Vec<ExprId>> = HashMap::new();
        for &e in order {
            for c in pool.children(e) {
                users.entry(c).or_default().push(e);
            }
        }
        let is_output: HashSet<ExprId> = outputs.iter().copied().collect();
        let is_sum = |e: ExprId| matches!(pool.node(e), Node::Add(..));
        let fused: HashSet<ExprId> = order
            .iter()
            .copied()
            .filter(|&m| {
                matches!(pool.node(m), Node::Mul(..))
                    && !is_output.contains(&m)
                    && users.get(&m).is_some_and(|u| u.iter().all(|&e| is_sum(e)))
            })
            .collect();
        let factors = |m: ExprId| match pool.node(m) {
            Node::Mul(x, y) if fused.contains(&m) => Some([x, y]),
            _ => None,
        };
        let mut fma = HashMap::new();
        for &e in order {
            if let Node::Add(a, b) = pool.node(e) {
                let operands = match (factors(a), factors(b)) {
                    (Some([x, y]), Some([z, w])) => vec![x, y, z, w],
                    (Some([x, y]), None) => vec![x, y, b],
                    (None, Some([x, y])) => vec![x, y, a],
                    (None, None) => continue,
                };
                fma.insert(e, operands);
            }
        }
        Fusion { fused, fma }
    }

    /// The operands of `e` once fused.
    fn children(&self, pool: &ExprPool, e: ExprId) -> Vec<ExprId> {
        match self.fma.get(&e) {
            Some(operands) => operands.clone(),
            None => pool.children(e),
        }
    }
}

/// One instruction to be: the node it computes (the sine of a `sin_cos`
/// pair, whose cosine is `cos`) and its operands once fused.
struct Unit {
    node: ExprId,
    cos: Option<ExprId>,
    operands: Vec<ExprId>,
}

/// The instructions of `order` (leaves and fused products have none; a
/// `sin`/`cos` pair is one), ordered by level: a leaf is at level 0, an
/// instruction one above its highest operand. Within a level, the
/// instructions other than sums and products come first (so each level's
/// sums and products are one run), each group in `order`'s order.
fn schedule(pool: &ExprPool, order: &[ExprId], fusion: &Fusion, pairs: &SinCosPairs) -> Vec<Unit> {
    let mut level: HashMap<ExprId, u32> = HashMap::with_capacity(order.len());
    let mut keyed: Vec<((u32, bool), Unit)> = Vec::new();
    for &e in order {
        if pool.children(e).is_empty() || fusion.fused.contains(&e) {
            continue; // leaves already have registers; fused products live in their sum
        }
        let (node, cos) = match pairs.pair_of(pool, e) {
            Some((s, _, _)) if level.contains_key(&s) => continue, // the pair's second
            Some((s, c, _)) => (s, Some(c)),
            None => (e, None),
        };
        let operands = fusion.children(pool, e);
        let l = 1 + operands
            .iter()
            .map(|c| level.get(c).copied().unwrap_or(0))
            .max()
            .unwrap_or(0);
        level.insert(node, l);
        if let Some(c) = cos {
            level.insert(c, l);
        }
        let uniform = cos.is_none()
            && matches!(
                pool.node(e),
                Node::Add(..) | Node::Mul(..) | Node::Powi(_, 2)
            );
        keyed.push((
            (l, uniform),
            Unit {
                node,
                cos,
                operands,
            },
        ));
    }
    keyed.sort_by_key(|(key, _)| *key); // stable: ties keep `order`'s order
    keyed.into_iter().map(|(_, unit)| unit).collect()
}

/// The last use (position in the schedule) of every operand; outputs live
/// forever.
fn last_uses(units: &[Unit], outputs: &[ExprId]) -> HashMap<ExprId, usize> {
    let mut last_use: HashMap<ExprId, usize> = HashMap::new();
    for (i, unit) in units.iter().enumerate() {
        for &c in &unit.operands {
            last_use.insert(c, i);
        }
    }
    for &o in outputs {
        last_use.insert(o, usize::MAX);
    }
    last_use
}

/// The execution form of `instrs`: each sum, product, square and
/// multiply-add as the uniform `r[d] = r[a] * r[b] + r[c] * r[e]` (`a + b =
/// a 1 + b 1`, `a b = a b + (−0) 1`: exact in every case of IEEE
/// arithmetic, signed zeros included), consecutive ones in one run; `one`
/// and `minus_zero` are the registers holding 1 and −0.
fn uniform(instrs: &[Instr], one: u32, minus_zero: u32) -> (Vec<Step>, Vec<[u32; 5]>) {
    let mut steps = Vec::new();
    let mut fmas: Vec<[u32; 5]> = Vec::with_capacity(instrs.len());
    for &ins in instrs {
        let fma = match ins {
            Instr::Add(d, a, b) => [d, a, one, b, one],
            Instr::Mul(d, a, b) => [d, a, b, minus_zero, one],
            Instr::MulAdd(d, a, b, c) => [d, a, b, c, one],
            Instr::MulMulAdd(d, a, b, c, e) => [d, a, b, c, e],
            Instr::Square(d, a) => [d, a, a, minus_zero, one],
            other => {
                steps.push(Step::Other(other));
                continue;
            }
        };
        let at = fmas.len() as u32;
        fmas.push(fma);
        match steps.last_mut() {
            Some(Step::Fmas(_, end)) if *end == at => *end = at + 1,
            _ => steps.push(Step::Fmas(at, at + 1)),
        }
    }
    (steps, fmas)
}

/// `sin` and `cos` of the same argument, computed by one `sin_cos`.
struct SinCosPairs {
    sin_of: HashMap<ExprId, ExprId>,
    cos_of: HashMap<ExprId, ExprId>,
}

impl SinCosPairs {
    fn find(pool: &ExprPool, order: &[ExprId]) -> SinCosPairs {
        let mut pairs = SinCosPairs {
            sin_of: HashMap::new(),
            cos_of: HashMap::new(),
        };
        for &e in order {
            match pool.node(e) {
                Node::Sin(a) => {
                    pairs.sin_of.insert(a, e);
                }
                Node::Cos(a) => {
                    pairs.cos_of.insert(a, e);
                }
                _ => {}
            }
        }
        pairs
    }

    /// `(sin, cos, argument)` when `e` is one of a pair.
    fn pair_of(&self, pool: &ExprPool, e: ExprId) -> Option<(ExprId, ExprId, ExprId)> {
        match pool.node(e) {
            Node::Sin(a) => self.cos_of.get(&a).map(|&c| (e, c, a)),
            Node::Cos(a) => self.sin_of.get(&a).map(|&s| (s, e, a)),
            _ => None,
        }
    }
}

/// The register of every computed node, with reuse after a last use.
struct Registers {
    of: HashMap<ExprId, u32>,
    free: Vec<u32>,
    next: u32,
    /// Registers below this one (inputs and constants) are never reused.
    permanent: u32,
}

impl Registers {
    /// Inputs and constants get permanent registers (the inputs first, in
    /// order); returns the constants `(register, value)` too. Errors when a
    /// variable is not an input.
    fn with_leaves(
        pool: &ExprPool,
        order: &[ExprId],
        inputs: &[Var],
    ) -> Result<(Registers, Vec<(u32, f64)>), SymbolicError> {
        let input_reg: HashMap<Var, u32> = inputs
            .iter()
            .enumerate()
            .map(|(i, &v)| (v, i as u32))
            .collect();
        let mut of: HashMap<ExprId, u32> = HashMap::new();
        let mut consts = Vec::new();
        let mut next = inputs.len() as u32;
        for &e in order {
            match pool.node(e) {
                Node::Const(c) => {
                    of.insert(e, next);
                    consts.push((next, c));
                    next += 1;
                }
                _ => {
                    if let Some(v) = pool.as_var(e) {
                        match input_reg.get(&v) {
                            Some(&r) => {
                                of.insert(e, r);
                            }
                            None => return Err(SymbolicError::TapeInputMissing { var: v }),
                        }
                    }
                }
            }
        }
        let regs = Registers {
            of,
            free: Vec::new(),
            next,
            permanent: next,
        };
        Ok((regs, consts))
    }

    /// The register of `e` (0 for a node without one, which compilation
    /// order rules out).
    fn of(&self, e: ExprId) -> u32 {
        self.of.get(&e).copied().unwrap_or(0)
    }

    fn assign(&mut self, e: ExprId, r: u32) {
        self.of.insert(e, r);
    }

    /// A free register, or a new one.
    fn alloc(&mut self) -> u32 {
        match self.free.pop() {
            Some(x) => x,
            None => {
                let x = self.next;
                self.next += 1;
                x
            }
        }
    }

    /// Frees the register of `x` when its last use is at position `i`.
    fn release_after(&mut self, x: ExprId, i: usize, last_use: &HashMap<ExprId, usize>) {
        if last_use.get(&x) == Some(&i) {
            if let Some(&rx) = self.of.get(&x) {
                if rx >= self.permanent && !self.free.contains(&rx) {
                    self.free.push(rx);
                }
            }
        }
    }
}

/// The steps over a register file of `N` (a power of two) registers:
/// every index is masked to `N - 1`, which the compiler knows to be in
/// bounds, so no index is checked (`Tape::compile` allocates every register
/// below `N`, so the mask never changes an index).
#[inline]
fn run_masked<const N: usize>(steps: &[Step], fmas: &[[u32; 5]], r: &mut [f64; N]) {
    let m = N - 1;
    for step in steps {
        match *step {
            Step::Fmas(start, end) => {
                for &[d, a, b, c, e] in fmas.get(start as usize..end as usize).unwrap_or(&[]) {
                    r[d as usize & m] = r[a as usize & m] * r[b as usize & m]
                        + r[c as usize & m] * r[e as usize & m];
                }
            }
            Step::Other(ins) => {
                let mut at = |i: u32| i as usize & m;
                other(ins, r, &mut at)
            }
        }
    }
}

/// The steps with checked indices (register files of other sizes).
fn run_checked(steps: &[Step], fmas: &[[u32; 5]], r: &mut [f64]) {
    for step in steps {
        match *step {
            Step::Fmas(start, end) => {
                for &[d, a, b, c, e] in fmas.get(start as usize..end as usize).unwrap_or(&[]) {
                    r[d as usize] = r[a as usize] * r[b as usize] + r[c as usize] * r[e as usize];
                }
            }
            Step::Other(ins) => other(ins, r, &mut |i| i as usize),
        }
    }
}

/// Writes `f(l)` into lane `l` of `to` for the first `W` lanes, leaving
/// the others as they are (the operands are read into `f` before, so a
/// destination that is also an operand is read first, as in [`other`]).
#[inline(always)]
fn write_first_lanes<const W: usize, const L: usize>(to: &mut [f64; L], f: impl Fn(usize) -> f64) {
    for (l, v) in to.iter_mut().enumerate().take(W) {
        *v = f(l);
    }
}

/// [`run_masked`] over the first `W` lanes of a lane register file: `N` (a
/// power of two) lane registers of `L` values each.
#[inline]
fn run_lanes_masked<const W: usize, const N: usize, const L: usize>(
    steps: &[Step],
    fmas: &[[u32; 5]],
    r: &mut [[f64; L]; N],
) {
    let m = N - 1;
    for step in steps {
        match *step {
            Step::Fmas(start, end) => {
                for &[d, a, b, c, e] in fmas.get(start as usize..end as usize).unwrap_or(&[]) {
                    let (x, y) = (r[a as usize & m], r[b as usize & m]);
                    let (z, w) = (r[c as usize & m], r[e as usize & m]);
                    write_first_lanes::<W, L>(&mut r[d as usize & m], |l| {
                        x[l] * y[l] + z[l] * w[l]
                    });
                }
            }
            Step::Other(ins) => other_lanes::<W, L>(ins, r, &mut |i| i as usize & m),
        }
    }
}

/// [`run_lanes_masked`] with checked indices (register files of other
/// sizes).
fn run_lanes_checked<const W: usize, const L: usize>(
    steps: &[Step],
    fmas: &[[u32; 5]],
    r: &mut [[f64; L]],
) {
    for step in steps {
        match *step {
            Step::Fmas(start, end) => {
                for &[d, a, b, c, e] in fmas.get(start as usize..end as usize).unwrap_or(&[]) {
                    let (x, y) = (r[a as usize], r[b as usize]);
                    let (z, w) = (r[c as usize], r[e as usize]);
                    write_first_lanes::<W, L>(&mut r[d as usize], |l| x[l] * y[l] + z[l] * w[l]);
                }
            }
            Step::Other(ins) => other_lanes::<W, L>(ins, r, &mut |i| i as usize),
        }
    }
}

/// [`other`] on the first `W` lanes of a lane register file: each lane's
/// operation is the scalar one (operands read before the result is
/// written).
#[inline]
fn other_lanes<const W: usize, const L: usize>(
    ins: Instr,
    r: &mut [[f64; L]],
    at: &mut impl FnMut(u32) -> usize,
) {
    fn unary<const W: usize, const L: usize>(
        r: &mut [[f64; L]],
        d: usize,
        a: usize,
        f: fn(f64) -> f64,
    ) {
        let x = r[a];
        write_first_lanes::<W, L>(&mut r[d], |l| f(x[l]));
    }
    match ins {
        Instr::Add(d, a, b) => {
            let (x, y) = (r[at(a)], r[at(b)]);
            write_first_lanes::<W, L>(&mut r[at(d)], |l| x[l] + y[l]);
        }
        Instr::Mul(d, a, b) => {
            let (x, y) = (r[at(a)], r[at(b)]);
            write_first_lanes::<W, L>(&mut r[at(d)], |l| x[l] * y[l]);
        }
        Instr::MulAdd(d, a, b, c) => {
            let (x, y, z) = (r[at(a)], r[at(b)], r[at(c)]);
            write_first_lanes::<W, L>(&mut r[at(d)], |l| x[l] * y[l] + z[l]);
        }
        Instr::MulMulAdd(d, a, b, c, e) => {
            let (x, y, z, w) = (r[at(a)], r[at(b)], r[at(c)], r[at(e)]);
            write_first_lanes::<W, L>(&mut r[at(d)], |l| x[l] * y[l] + z[l] * w[l]);
        }
        Instr::Div(d, a, b) => {
            let (x, y) = (r[at(a)], r[at(b)]);
            write_first_lanes::<W, L>(&mut r[at(d)], |l| x[l] / y[l]);
        }
        Instr::Square(d, a) => unary::<W, L>(r, at(d), at(a), |x| x * x),
        Instr::Powi(d, a, n) => {
            let x = r[at(a)];
            write_first_lanes::<W, L>(&mut r[at(d)], |l| x[l].powi(n));
        }
        Instr::Powf(d, a, b) => {
            let (x, y) = (r[at(a)], r[at(b)]);
            write_first_lanes::<W, L>(&mut r[at(d)], |l| x[l].powf(y[l]));
        }
        Instr::Sin(d, a) => unary::<W, L>(r, at(d), at(a), trig::sin),
        Instr::Cos(d, a) => unary::<W, L>(r, at(d), at(a), trig::cos),
        Instr::SinCos(s, c, a) => {
            let x = r[at(a)];
            let mut pairs = [(0.0, 0.0); L];
            for (pair, &v) in pairs.iter_mut().zip(&x).take(W) {
                *pair = trig::sin_cos(v);
            }
            write_first_lanes::<W, L>(&mut r[at(s)], |l| pairs[l].0);
            write_first_lanes::<W, L>(&mut r[at(c)], |l| pairs[l].1);
        }
        Instr::Sqrt(d, a) => unary::<W, L>(r, at(d), at(a), f64::sqrt),
        Instr::Exp(d, a) => unary::<W, L>(r, at(d), at(a), f64::exp),
        Instr::Ln(d, a) => unary::<W, L>(r, at(d), at(a), f64::ln),
        Instr::Abs(d, a) => unary::<W, L>(r, at(d), at(a), f64::abs),
        Instr::Sign(d, a) => unary::<W, L>(r, at(d), at(a), super::expr::sign),
    }
}

/// One instruction in `r`, registers mapped to indices by `at`.
#[inline]
fn other(ins: Instr, r: &mut [f64], at: &mut impl FnMut(u32) -> usize) {
    match ins {
        Instr::Add(d, a, b) => r[at(d)] = r[at(a)] + r[at(b)],
        Instr::Mul(d, a, b) => r[at(d)] = r[at(a)] * r[at(b)],
        Instr::MulAdd(d, a, b, c) => r[at(d)] = r[at(a)] * r[at(b)] + r[at(c)],
        Instr::MulMulAdd(d, a, b, c, e) => r[at(d)] = r[at(a)] * r[at(b)] + r[at(c)] * r[at(e)],
        Instr::Div(d, a, b) => r[at(d)] = r[at(a)] / r[at(b)],
        Instr::Square(d, a) => {
            let x = r[at(a)];
            r[at(d)] = x * x
        }
        Instr::Powi(d, a, n) => r[at(d)] = r[at(a)].powi(n),
        Instr::Powf(d, a, b) => r[at(d)] = r[at(a)].powf(r[at(b)]),
        Instr::Sin(d, a) => r[at(d)] = trig::sin(r[at(a)]),
        Instr::Cos(d, a) => r[at(d)] = trig::cos(r[at(a)]),
        Instr::SinCos(s, c, a) => {
            let (sv, cv) = trig::sin_cos(r[at(a)]);
            r[at(s)] = sv;
            r[at(c)] = cv;
        }
        Instr::Sqrt(d, a) => r[at(d)] = r[at(a)].sqrt(),
        Instr::Exp(d, a) => r[at(d)] = r[at(a)].exp(),
        Instr::Ln(d, a) => r[at(d)] = r[at(a)].ln(),
        Instr::Abs(d, a) => r[at(d)] = r[at(a)].abs(),
        Instr::Sign(d, a) => r[at(d)] = super::expr::sign(r[at(a)]),
    }
}
