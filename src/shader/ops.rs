//! Op counts from the naga IR: [`pass_ops`] walks the specialized variant of a pass
//! (the module that is written as SPIR-V) and counts its floating-point arithmetic,
//! transcendental calls, texture reads and memory reads, see [`OpCounts`] for the
//! rules. In the shader layer so the frame plan's cost model
//! ([`crate::plan::cost`]) and the benchmarks ([`crate::bench::roofline`]) share it.

use std::cell::RefCell;
use std::collections::{HashMap, HashSet};

use crate::shader::{self, Variant};
use crate::{Error, Result};

/// FLOPs credited to one transcendental (sqrt, inversesqrt, exp, exp2, log, log2, pow,
/// sin, cos, tan, asin, acos, atan, atan2, …) per component: 1, the usual GPU
/// convention of one special-function instruction. On lavapipe these are polynomial
/// expansions costing more, so [`OpCounts::transcendental`] is kept apart to re-weight.
pub const TRANSCENDENTAL_FLOPS: f64 = 1.0;

/// FLOPs credited to one filtered texture read (`textureLod`): 24 = bilinear
/// filtering of 4 channels, 3 lerps per channel, 2 FLOPs per lerp. Trilinear reads
/// (fractional lod) do twice that and more; this is a lower bound.
pub const TEXTURE_SAMPLE_FLOPS: f64 = 24.0;

/// Floating-point operations, counted statically from the naga IR.
///
/// Rules, per component of the result (f32 scalars and vectors only; integer and
/// boolean operations, comparisons, selects, loads and stores count 0):
/// `+ - * /` 1; unary minus 0; `fma` 2; `mix` 3; `min max abs floor ceil fract
/// round trunc sign step saturate` 1; `clamp` 2; `dot` over n components 2n − 1;
/// `length` 2n − 1 plus a sqrt; `distance` 3n − 1 plus a sqrt; `normalize` 3n − 1
/// plus an inversesqrt; `cross` 9; matrix × vector r(2c − 1). Every expression is
/// counted once where it is emitted; a call adds the callee's counts; both arms of an
/// `if` whose condition is not a constant are counted (an upper bound), as is the
/// largest case of a non-constant `switch`; a branch or switch on a constant (a
/// specialization constant, after naga resolves the variant) counts only the taken
/// path, so a specialized BRDF counts one model.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OpCounts {
    /// Adds, multiplies etc. by the rules above (FMA = 2).
    pub arith: f64,
    /// Transcendental operations (component count).
    pub transcendental: f64,
    /// Texture reads.
    pub texture_samples: f64,
    /// Of those, the reads at a constant level 0 (bilinear, full resolution).
    #[serde(default)]
    pub texture_lod0: f64,
    /// Memory reads: loads through a storage or uniform buffer (one per load
    /// expression, whatever its width). Not FLOPs; kept for the cost model
    /// ([`crate::plan::cost`]).
    #[serde(default)]
    pub loads: f64,
    /// Of those, the loads in a loop with a constant trip count nested in another
    /// loop: in burnish's shaders the CDF bisection steps, each address depending on
    /// the previous read (charged at the dependent-read rate; the rest at the
    /// independent-read rate).
    #[serde(default)]
    pub chained_loads: f64,
    /// Storage-image reads (`imageLoad`, one per expression): the G-buffer and
    /// per-pixel material reads, at their own measured rate in the cost model.
    #[serde(default)]
    pub image_loads: f64,
    /// Storage-image writes (`imageStore` statements).
    #[serde(default)]
    pub image_stores: f64,
    /// Integer and boolean operations (comparisons, selects, bit operations) and
    /// conversions, per component. Not FLOPs; the cost model charges them at the
    /// measured integer rate ([`crate::plan::cost::Ceilings::integer_g`]).
    #[serde(default)]
    pub int_ops: f64,
}

impl OpCounts {
    /// FLOPs with transcendentals at [`TRANSCENDENTAL_FLOPS`] and texture reads at
    /// [`TEXTURE_SAMPLE_FLOPS`].
    pub fn flops(&self) -> f64 {
        self.arith
            + TRANSCENDENTAL_FLOPS * self.transcendental
            + TEXTURE_SAMPLE_FLOPS * self.texture_samples
    }

    fn add(&mut self, o: OpCounts) {
        self.arith += o.arith;
        self.transcendental += o.transcendental;
        self.texture_samples += o.texture_samples;
        self.texture_lod0 += o.texture_lod0;
        self.loads += o.loads;
        self.chained_loads += o.chained_loads;
        self.image_loads += o.image_loads;
        self.image_stores += o.image_stores;
        self.int_ops += o.int_ops;
    }

    /// Every count multiplied by `k`.
    pub fn scaled(self, k: f64) -> OpCounts {
        OpCounts {
            arith: self.arith * k,
            transcendental: self.transcendental * k,
            texture_samples: self.texture_samples * k,
            texture_lod0: self.texture_lod0 * k,
            loads: self.loads * k,
            chained_loads: self.chained_loads * k,
            image_loads: self.image_loads * k,
            image_stores: self.image_stores * k,
            int_ops: self.int_ops * k,
        }
    }

    /// `self + k · o`: fixed + N × per-sample.
    pub fn plus_times(self, k: f64, o: OpCounts) -> OpCounts {
        let mut r = self;
        r.add(o.scaled(k));
        r
    }

    fn max(self, o: OpCounts) -> OpCounts {
        if o.flops() > self.flops() {
            o
        } else {
            self
        }
    }
}

/// The counts of a pass split by where they run: once per pixel, or inside a loop.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PassOps {
    /// Operations outside every loop (executed once per invocation).
    pub fixed: OpCounts,
    /// Operations inside loops, each counted once: per sample for the environment
    /// passes, whose loops run once per sample (per light for the direct pass). A loop
    /// nested in the sample loop with a constant trip count (the 24-step bisections of
    /// `sequence.glsl` and `env_sampling.glsl`, the FIS probes) counts every trip;
    /// other nested loops (the row loop of `grid`) count once per sample. With
    /// [`RunValues`], a loop outside every loop counts its trips / their `loop_count`.
    pub in_loops: OpCounts,
}

/// What is known, when a pass is planned, of the values it runs with beyond its
/// variant: push-constant members by name (`samples`, `light_samples`, …), and the
/// loop count the caller multiplies [`PassOps::in_loops`] by.
///
/// With them a branch on a push constant counts the arm that runs (`split`'s
/// `if (pc.p.split_lights == 2u)` picks one of its three estimators), and a loop
/// outside every loop whose trip count they fix (`for (i = 0; i < n_b; i++)` with
/// `n_b = pc.p.samples - pc.p.light_samples`) is weighed by its trip count over
/// `loop_count`, so two loops dividing N between them add up to N. Without them (the
/// default) every such loop counts once per `loop_count`, as each of the environment
/// passes' sample loops runs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunValues {
    /// Push-constant members (the last member name of `pc.p.samples`) and their values.
    pub push_constants: Vec<(&'static str, u64)>,
    /// The loop count of [`PassOps::in_loops`]: the samples of an environment pass.
    pub loop_count: u64,
}

impl RunValues {
    fn push_constant(&self, name: &str) -> Option<u64> {
        self.push_constants
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| *v)
    }
}

/// Counts the operations of a pass's entry point, for the given variant.
pub fn pass_ops(pass: &str, variant: &Variant) -> Result<PassOps> {
    pass_ops_with(pass, variant, &RunValues::default())
}

/// [`pass_ops`] with the run-time values the plan knows ([`RunValues`]).
pub fn pass_ops_with(pass: &str, variant: &Variant, run: &RunValues) -> Result<PassOps> {
    let (module, info) = shader::compile::module(pass, variant)?;
    let ep = module
        .entry_points
        .iter()
        .position(|e| e.name == shader::compile::ENTRY)
        .ok_or_else(|| Error::Shader {
            file: pass.into(),
            message: "no entry point `main`".into(),
        })?;
    let counter = Counter {
        module: &module,
        info: &info,
        run,
    };
    let f = &module.entry_points[ep].function;
    let frame = Frame::new(f, info.get_entry_point(ep), Vec::new());
    let mut ops = PassOps::default();
    counter.block(&frame, &f.body, false, &mut ops, 0);
    Ok(frame.longest(ops))
}

/// Calls deeper than this are refused (GLSL has no recursion; this guards the walk).
const MAX_CALL_DEPTH: usize = 64;

struct Counter<'a> {
    module: &'a naga::Module,
    info: &'a naga::valid::ModuleInfo,
    run: &'a RunValues,
}

/// One function being walked, with the arguments of the call that reached it where
/// they are constants (so `sum_brdf_samples(…, filtered = false)` skips the FIS arm).
struct Frame<'a> {
    f: &'a naga::Function,
    fi: &'a naga::valid::FunctionInfo,
    args: Vec<Option<u64>>,
    /// Evaluated expressions and locals of this frame: without them, every `if`
    /// condition met while looking for a local's stores is evaluated again, which
    /// grows exponentially with the nesting of ternaries.
    memo: RefCell<HashMap<naga::Handle<naga::Expression>, Option<u64>>>,
    locals: RefCell<HashMap<naga::Handle<naga::LocalVariable>, Option<u64>>>,
    /// Locals being worked out now, and those of them that the current evaluation read
    /// (its result is then provisional and not memoized).
    pending: RefCell<HashSet<naga::Handle<naga::LocalVariable>>>,
    cycles: RefCell<HashSet<naga::Handle<naga::LocalVariable>>>,
    /// The counts of the paths that returned early (`if (c) { …; return; }` outside
    /// every loop), each from the function's start: [`Frame::longest`] weighs them
    /// against the path that falls through.
    finished: RefCell<Vec<PassOps>>,
}

impl<'a> Frame<'a> {
    fn new(
        f: &'a naga::Function,
        fi: &'a naga::valid::FunctionInfo,
        args: Vec<Option<u64>>,
    ) -> Frame<'a> {
        Frame {
            f,
            fi,
            args,
            memo: RefCell::default(),
            locals: RefCell::default(),
            pending: RefCell::default(),
            cycles: RefCell::default(),
            finished: RefCell::default(),
        }
    }

    /// The longest of the function's paths: `through` (the walk's count to its end)
    /// and the early returns; a pixel runs one of them, so adding them would charge
    /// it both (prefiltered's `if (unshaded) { imageStore(…); return; }` counted two
    /// stores). The longest by FLOPs, fixed and in-loop parts apart, as for a switch.
    fn longest(&self, through: PassOps) -> PassOps {
        self.finished
            .borrow()
            .iter()
            .fold(through, |acc, p| PassOps {
                fixed: acc.fixed.max(p.fixed),
                in_loops: acc.in_loops.max(p.in_loops),
            })
    }
}

/// Expression evaluations deeper than this give up (not a constant).
const MAX_EVAL_DEPTH: usize = 32;

impl Counter<'_> {
    fn block(
        &self,
        fr: &Frame,
        block: &naga::Block,
        in_loop: bool,
        ops: &mut PassOps,
        depth: usize,
    ) -> bool {
        use naga::Statement as S;
        for (at, stmt) in block.iter().enumerate() {
            match stmt {
                // The rest of the function does not run after a return reached on
                // every path (`if (constant) { return …; }` in a specialized variant).
                S::Return { .. } | S::Kill => return true,
                S::Emit(range) => {
                    let mut c = OpCounts::default();
                    for h in range.clone() {
                        c.add(self.expression(fr, h));
                    }
                    add(ops, c, in_loop);
                }
                S::ImageStore { .. } => {
                    let c = OpCounts {
                        image_stores: 1.0,
                        ..OpCounts::default()
                    };
                    add(ops, c, in_loop);
                }
                S::Block(b) => {
                    let ended = self.block(fr, b, in_loop, ops, depth);
                    if ended {
                        return true;
                    }
                }
                S::If {
                    condition,
                    accept,
                    reject,
                } => match self.eval(fr, *condition, 0) {
                    Some(v) => {
                        let taken = if v != 0 { accept } else { reject };
                        if self.block(fr, taken, in_loop, ops, depth) {
                            return true;
                        }
                    }
                    // Outside loops, an arm that returns on every path ends the
                    // pixel's path there: it is kept apart (Frame::finished) and
                    // the rest of the function counts the other arm only.
                    None if !in_loop => {
                        let mut a = *ops;
                        let a_ends = self.block(fr, accept, in_loop, &mut a, depth);
                        let mut r = *ops;
                        let r_ends = self.block(fr, reject, in_loop, &mut r, depth);
                        match (a_ends, r_ends) {
                            (true, true) => {
                                fr.finished.borrow_mut().push(a);
                                *ops = r;
                                return true;
                            }
                            (true, false) => {
                                fr.finished.borrow_mut().push(a);
                                *ops = r;
                            }
                            (false, true) => {
                                fr.finished.borrow_mut().push(r);
                                *ops = a;
                            }
                            // Both arms fall through: both are counted, as in a loop
                            // (an upper bound where the lanes diverge).
                            (false, false) => {
                                *ops = a;
                                self.block(fr, reject, in_loop, ops, depth);
                            }
                        }
                    }
                    None => {
                        self.block(fr, accept, in_loop, ops, depth);
                        self.block(fr, reject, in_loop, ops, depth);
                    }
                },
                S::Switch { selector, cases } => {
                    // From a case, fall-through continues into the following ones.
                    let run_from = |start: usize, ops: &mut PassOps| {
                        for c in &cases[start..] {
                            self.block(fr, &c.body, in_loop, ops, depth);
                            // naga marks a case that ends in `return` as falling
                            // through; it does not.
                            let ends = matches!(
                                c.body.last(),
                                Some(S::Return { .. } | S::Break | S::Continue | S::Kill)
                            );
                            if !c.fall_through || ends {
                                break;
                            }
                        }
                    };
                    match self.eval(fr, *selector, 0).map(|v| taken_case(cases, v)) {
                        Some(Some(i)) => run_from(i, ops),
                        Some(None) => {}
                        None => {
                            let mut worst = PassOps::default();
                            for i in 0..cases.len() {
                                let mut o = PassOps::default();
                                run_from(i, &mut o);
                                worst.fixed = worst.fixed.max(o.fixed);
                                worst.in_loops = worst.in_loops.max(o.in_loops);
                            }
                            ops.fixed.add(worst.fixed);
                            ops.in_loops.add(worst.in_loops);
                        }
                    }
                }
                S::Loop {
                    body, continuing, ..
                } if !in_loop && self.run.loop_count > 0 => {
                    let mut inner = PassOps::default();
                    self.block(fr, body, true, &mut inner, depth);
                    self.block(fr, continuing, true, &mut inner, depth);
                    // A loop of the pass's own: weighed by its trips over the loop
                    // count where the run-time values fix them (RunValues), else once.
                    let weight = self
                        .run_trip_count(fr, &block[..at], body)
                        .map_or(1.0, |t| t as f64 / self.run.loop_count as f64);
                    ops.in_loops.add(inner.in_loops.scaled(weight));
                }
                S::Loop {
                    body, continuing, ..
                } => match in_loop.then(|| self.trip_count(fr, body)).flatten() {
                    // Nested in the sample loop with a constant trip count (the
                    // bisections, the FIS probes): every trip runs.
                    Some(trips) => {
                        let mut inner = PassOps::default();
                        self.block(fr, body, true, &mut inner, depth);
                        self.block(fr, continuing, true, &mut inner, depth);
                        inner.in_loops.chained_loads = inner.in_loops.loads;
                        ops.in_loops.add(inner.in_loops.scaled(trips as f64));
                    }
                    None => {
                        self.block(fr, body, true, ops, depth);
                        self.block(fr, continuing, true, ops, depth);
                    }
                },
                S::Call {
                    function,
                    arguments,
                    ..
                } if depth < MAX_CALL_DEPTH => {
                    let callee = Frame::new(
                        &self.module.functions[*function],
                        &self.info[*function],
                        arguments.iter().map(|a| self.eval(fr, *a, 0)).collect(),
                    );
                    let mut inner = PassOps::default();
                    // Walked as if inlined: a loop in a callee called from the sample
                    // loop is nested in it.
                    self.block(&callee, &callee.f.body, in_loop, &mut inner, depth + 1);
                    let inner = callee.longest(inner);
                    // A callee's fixed part runs wherever the call is.
                    add(ops, inner.fixed, in_loop);
                    ops.in_loops.add(inner.in_loops);
                }
                _ => {}
            }
        }
        false
    }

    /// The trip count of a `for (k = 0; k < n; k++)` loop with a constant `n`, as the
    /// GLSL front end writes it: the body opens with `if (!(k < n)) break;`. The loop
    /// variable is taken to start at 0 (its declared initializer, when it has one, must
    /// be 0), as in every constant-count loop under `shaders/`.
    fn trip_count(&self, fr: &Frame, body: &naga::Block) -> Option<u64> {
        use naga::Expression as E;
        let (lv, right) = self.loop_bound(fr, body)?;
        if let Some(init) = fr.f.local_variables[lv].init {
            if self.eval(fr, init, 0) != Some(0) {
                return None;
            }
        }
        let n = match &fr.f.expressions[right] {
            E::Constant(c) => self.eval_global(self.module.constants[*c].init, 0),
            e => literal(e),
        }?;
        // Beyond lavapipe's loop limit nothing is constant-count in practice.
        (n <= 65_535).then_some(n)
    }

    /// The trip count of a `for (k = a; k < b; k++)` loop whose `a` and `b` the
    /// variant and the run-time values ([`RunValues`]) fix: `a` from the loop
    /// variable's last store before the loop in `preceding` (or its initializer).
    fn run_trip_count(
        &self,
        fr: &Frame,
        preceding: &[naga::Statement],
        body: &naga::Block,
    ) -> Option<u64> {
        let (lv, right) = self.loop_bound(fr, body)?;
        let start = preceding
            .iter()
            .rev()
            .find_map(|st| match st {
                naga::Statement::Store { pointer, value }
                    if matches!(fr.f.expressions[*pointer], naga::Expression::LocalVariable(l) if l == lv) =>
                {
                    Some(*value)
                }
                _ => None,
            })
            .or(fr.f.local_variables[lv].init)?;
        let (a, b) = (self.eval(fr, start, 0)?, self.eval(fr, right, 0)?);
        Some(b.saturating_sub(a))
    }

    /// The loop variable and bound of a loop whose body opens, as the GLSL front end
    /// writes a `for`, with `if (!(k < bound)) break;`.
    fn loop_bound(
        &self,
        fr: &Frame,
        body: &naga::Block,
    ) -> Option<(
        naga::Handle<naga::LocalVariable>,
        naga::Handle<naga::Expression>,
    )> {
        use naga::{Expression as E, Statement as S};
        let cond = body.iter().find_map(|st| match st {
            S::If {
                condition,
                accept,
                reject,
            } if reject.is_empty() && matches!(accept.first(), Some(S::Break)) => Some(*condition),
            _ => None,
        })?;
        let E::Unary {
            op: naga::UnaryOperator::LogicalNot,
            expr,
        } = fr.f.expressions[cond]
        else {
            return None;
        };
        let E::Binary {
            op: naga::BinaryOperator::Less,
            left,
            right,
        } = fr.f.expressions[expr]
        else {
            return None;
        };
        let E::Load { pointer } = fr.f.expressions[left] else {
            return None;
        };
        let E::LocalVariable(lv) = fr.f.expressions[pointer] else {
            return None;
        };
        Some((lv, right))
    }

    /// The value of an expression that is constant in this variant and call (bools as
    /// 0/1), if it is one.
    fn eval(&self, fr: &Frame, h: naga::Handle<naga::Expression>, depth: usize) -> Option<u64> {
        if let Some(v) = fr.memo.borrow().get(&h) {
            return *v;
        }
        let outer = std::mem::take(&mut *fr.cycles.borrow_mut());
        let v = self.eval_uncached(fr, h, depth);
        let mut cycles = fr.cycles.borrow_mut();
        // A value that read a local still being worked out is provisional (`None`
        // breaks the cycle): kept, it would hide `if (filtered)` once `filtered` is
        // known.
        if cycles.is_empty() {
            fr.memo.borrow_mut().insert(h, v);
        }
        cycles.extend(outer);
        v
    }

    fn eval_uncached(
        &self,
        fr: &Frame,
        h: naga::Handle<naga::Expression>,
        depth: usize,
    ) -> Option<u64> {
        use naga::Expression as E;
        if depth > MAX_EVAL_DEPTH {
            return None;
        }
        let d = depth + 1;
        match &fr.f.expressions[h] {
            E::Constant(c) => self.eval_global(self.module.constants[*c].init, d),
            E::FunctionArgument(i) => fr.args.get(*i as usize).copied().flatten(),
            E::Unary {
                op: naga::UnaryOperator::LogicalNot,
                expr,
            } => self.eval(fr, *expr, d).map(|v| u64::from(v == 0)),
            E::Binary { op, left, right } => {
                binary(*op, self.eval(fr, *left, d)?, self.eval(fr, *right, d)?)
            }
            E::Select {
                condition,
                accept,
                reject,
            } => {
                let c = self.eval(fr, *condition, d)?;
                self.eval(fr, if c != 0 { *accept } else { *reject }, d)
            }
            // A local with one reaching store of a constant: the GLSL front end keeps
            // `uint kind = c ? a : b;` as locals written in the arms of an `if`, and
            // copies arguments into locals.
            E::Load { pointer } => {
                let E::LocalVariable(lv) = fr.f.expressions[*pointer] else {
                    return self.push_constant(fr, h);
                };
                if let Some(v) = fr.locals.borrow().get(&lv) {
                    if v.is_none() && fr.pending.borrow().contains(&lv) {
                        fr.cycles.borrow_mut().insert(lv);
                    }
                    return *v;
                }
                // Not a constant while being worked out: breaks cycles through
                // conditions that read the same local.
                fr.locals.borrow_mut().insert(lv, None);
                fr.pending.borrow_mut().insert(lv);
                let mut stores = Vec::new();
                self.collect_stores(fr, &fr.f.body, lv, &mut stores, d);
                if let Some(init) = fr.f.local_variables[lv].init {
                    stores.push(init);
                }
                let v = match stores.as_slice() {
                    [only] => self.eval(fr, *only, d),
                    _ => None,
                };
                fr.pending.borrow_mut().remove(&lv);
                let mut cycles = fr.cycles.borrow_mut();
                cycles.remove(&lv);
                if cycles.is_empty() {
                    fr.locals.borrow_mut().insert(lv, v);
                } else {
                    fr.locals.borrow_mut().remove(&lv);
                }
                v
            }
            E::AccessIndex { .. } => self.push_constant(fr, h),
            E::Math {
                fun: fun @ (naga::MathFunction::Min | naga::MathFunction::Max),
                arg,
                arg1: Some(arg1),
                ..
            } => {
                let (a, b) = (self.eval(fr, *arg, d)?, self.eval(fr, *arg1, d)?);
                // Ordered as u32 and i32 alike only below 2³¹ (see `binary`).
                (a <= i32::MAX as u64 && b <= i32::MAX as u64).then(|| {
                    if *fun == naga::MathFunction::Min {
                        a.min(b)
                    } else {
                        a.max(b)
                    }
                })
            }
            e => literal(e),
        }
    }

    /// The value of a push-constant member in [`RunValues`], where `h` reads one:
    /// `pc.p.samples`, which the GLSL front end writes as member accesses of the loaded
    /// block (or as a load through member pointers).
    fn push_constant(&self, fr: &Frame, h: naga::Handle<naga::Expression>) -> Option<u64> {
        self.push_constant_member(fr, h)
            .and_then(|name| self.run.push_constant(name))
    }

    /// The member name of a push-constant access (`pc.p.samples` → `samples`).
    fn push_constant_member(
        &self,
        fr: &Frame,
        mut h: naga::Handle<naga::Expression>,
    ) -> Option<&str> {
        use naga::Expression as E;
        let mut path = Vec::new();
        let global = loop {
            match fr.f.expressions[h] {
                E::AccessIndex { base, index } => {
                    path.push(index);
                    h = base;
                }
                E::Load { pointer } => h = pointer,
                E::GlobalVariable(g) => break &self.module.global_variables[g],
                _ => return None,
            }
        };
        if global.space != naga::AddressSpace::Immediate {
            return None;
        }
        let (mut ty, mut name) = (global.ty, None);
        for &i in path.iter().rev() {
            let naga::TypeInner::Struct { members, .. } = &self.module.types[ty].inner else {
                return None;
            };
            let m = members.get(i as usize)?;
            (ty, name) = (m.ty, m.name.as_deref());
        }
        name
    }

    fn eval_global(&self, h: naga::Handle<naga::Expression>, depth: usize) -> Option<u64> {
        use naga::Expression as E;
        if depth > MAX_EVAL_DEPTH {
            return None;
        }
        match &self.module.global_expressions[h] {
            E::Constant(c) => self.eval_global(self.module.constants[*c].init, depth + 1),
            E::Binary { op, left, right } => binary(
                *op,
                self.eval_global(*left, depth + 1)?,
                self.eval_global(*right, depth + 1)?,
            ),
            e => literal(e),
        }
    }

    /// Values stored to local `lv` in `block`, skipping arms of `if`s and `switch`es
    /// that are constant and not taken.
    fn collect_stores(
        &self,
        fr: &Frame,
        block: &naga::Block,
        lv: naga::Handle<naga::LocalVariable>,
        out: &mut Vec<naga::Handle<naga::Expression>>,
        depth: usize,
    ) {
        use naga::Statement as S;
        for stmt in block.iter() {
            match stmt {
                S::Store { pointer, value } => {
                    if matches!(fr.f.expressions[*pointer], naga::Expression::LocalVariable(l) if l == lv)
                    {
                        out.push(*value);
                    }
                }
                S::Block(b) => self.collect_stores(fr, b, lv, out, depth),
                S::If {
                    condition,
                    accept,
                    reject,
                } => match self.eval(fr, *condition, depth) {
                    Some(0) => self.collect_stores(fr, reject, lv, out, depth),
                    Some(_) => self.collect_stores(fr, accept, lv, out, depth),
                    None => {
                        self.collect_stores(fr, accept, lv, out, depth);
                        self.collect_stores(fr, reject, lv, out, depth);
                    }
                },
                S::Switch { cases, .. } => {
                    for c in cases {
                        self.collect_stores(fr, &c.body, lv, out, depth);
                    }
                }
                S::Loop {
                    body, continuing, ..
                } => {
                    self.collect_stores(fr, body, lv, out, depth);
                    self.collect_stores(fr, continuing, lv, out, depth);
                }
                _ => {}
            }
        }
    }

    fn expression(&self, fr: &Frame, h: naga::Handle<naga::Expression>) -> OpCounts {
        let (f, fi) = (fr.f, fr.fi);
        use naga::{BinaryOperator as B, Expression as E, MathFunction as M};
        let types = &self.module.types;
        let shape = |h: naga::Handle<naga::Expression>| -> Option<(u32, u32)> {
            // (columns, rows) of a float value: scalars (1, 1), vectors (1, n).
            match fi[h].ty.inner_with(types) {
                naga::TypeInner::Scalar(s) if s.kind == naga::ScalarKind::Float => Some((1, 1)),
                naga::TypeInner::Vector { size, scalar }
                    if scalar.kind == naga::ScalarKind::Float =>
                {
                    Some((1, *size as u32))
                }
                naga::TypeInner::Matrix { columns, rows, .. } => {
                    Some((*columns as u32, *rows as u32))
                }
                _ => None,
            }
        };
        let load = OpCounts {
            loads: 1.0,
            ..OpCounts::default()
        };
        let components = |h: naga::Handle<naga::Expression>| -> f64 {
            match fi[h].ty.inner_with(types) {
                naga::TypeInner::Vector { size, .. } => f64::from(*size as u32),
                _ => 1.0,
            }
        };
        let int_ops = |n: f64| OpCounts {
            int_ops: n,
            ..OpCounts::default()
        };
        match &f.expressions[h] {
            E::Load { pointer } if self.is_buffer(f, *pointer) => return load,
            E::ImageLoad { .. } => {
                return OpCounts {
                    image_loads: 1.0,
                    ..OpCounts::default()
                }
            }
            // Conversions, and integer and boolean work (comparisons included).
            E::As { .. } => return int_ops(components(h)),
            E::Binary { .. } | E::Select { .. } | E::Math { .. } if shape(h).is_none() => {
                return int_ops(components(h))
            }
            _ => {}
        }
        let Some((_, n)) = shape(h) else {
            return OpCounts::default();
        };
        let n = f64::from(n);
        let arith = |a: f64| OpCounts {
            arith: a,
            ..OpCounts::default()
        };
        let trans = |a: f64, t: f64| OpCounts {
            arith: a,
            transcendental: t,
            ..OpCounts::default()
        };
        match &f.expressions[h] {
            E::Binary { op, left, right } => match op {
                B::Add | B::Subtract | B::Divide | B::Modulo => arith(n),
                B::Multiply => match (shape(*left), shape(*right)) {
                    // matrix (c columns, r rows) × vector: r dot products of length c.
                    (Some((c, r)), Some((1, _))) if c > 1 => {
                        arith(f64::from(r) * (2.0 * f64::from(c) - 1.0))
                    }
                    _ => arith(n),
                },
                _ => OpCounts::default(),
            },
            E::Math { fun, arg, .. } => {
                let m = shape(*arg).map_or(n, |(_, r)| f64::from(r));
                match fun {
                    M::Fma => arith(2.0 * n),
                    M::Mix => arith(3.0 * n),
                    M::Clamp => arith(2.0 * n),
                    M::Min
                    | M::Max
                    | M::Abs
                    | M::Floor
                    | M::Ceil
                    | M::Fract
                    | M::Round
                    | M::Trunc
                    | M::Sign
                    | M::Step
                    | M::Saturate => arith(n),
                    M::Dot => arith(2.0 * m - 1.0),
                    M::Length => trans(2.0 * m - 1.0, 1.0),
                    M::Distance => trans(3.0 * m - 1.0, 1.0),
                    M::Normalize => trans(3.0 * m - 1.0, 1.0),
                    M::Cross => arith(9.0),
                    M::Sqrt
                    | M::InverseSqrt
                    | M::Exp
                    | M::Exp2
                    | M::Log
                    | M::Log2
                    | M::Pow
                    | M::Sin
                    | M::Cos
                    | M::Tan
                    | M::Asin
                    | M::Acos
                    | M::Atan
                    | M::Atan2
                    | M::Sinh
                    | M::Cosh
                    | M::Tanh => trans(0.0, n),
                    _ => OpCounts::default(),
                }
            }
            E::ImageSample { level, .. } => {
                // Level 0 (a constant 0, e.g. `env_radiance(dir, 0.0)`): bilinear, and
                // at full resolution, so a different rate from the filtered levels.
                let lod0 = match level {
                    naga::SampleLevel::Zero => true,
                    naga::SampleLevel::Exact(l) => self.eval(fr, *l, 0) == Some(0),
                    _ => false,
                };
                OpCounts {
                    texture_samples: 1.0,
                    texture_lod0: if lod0 { 1.0 } else { 0.0 },
                    ..OpCounts::default()
                }
            }
            _ => OpCounts::default(),
        }
    }
}

impl Counter<'_> {
    /// Whether `pointer` points into a storage or uniform buffer.
    fn is_buffer(&self, f: &naga::Function, mut pointer: naga::Handle<naga::Expression>) -> bool {
        use naga::Expression as E;
        loop {
            match f.expressions[pointer] {
                E::Access { base, .. } | E::AccessIndex { base, .. } => pointer = base,
                E::GlobalVariable(g) => {
                    return matches!(
                        self.module.global_variables[g].space,
                        naga::AddressSpace::Storage { .. } | naga::AddressSpace::Uniform
                    )
                }
                _ => return false,
            }
        }
    }
}

fn add(ops: &mut PassOps, c: OpCounts, in_loop: bool) {
    if in_loop {
        ops.in_loops.add(c);
    } else {
        ops.fixed.add(c);
    }
}

/// The case a switch on the constant `v` enters, if any.
fn taken_case(cases: &[naga::SwitchCase], v: u64) -> Option<usize> {
    cases
        .iter()
        .position(|c| match c.value {
            naga::SwitchValue::U32(x) => u64::from(x) == v,
            naga::SwitchValue::I32(x) => x as u64 == v,
            naga::SwitchValue::Default => false,
        })
        .or_else(|| {
            cases
                .iter()
                .position(|c| c.value == naga::SwitchValue::Default)
        })
}

fn literal(e: &naga::Expression) -> Option<u64> {
    match e {
        naga::Expression::Literal(naga::Literal::U32(v)) => Some(u64::from(*v)),
        naga::Expression::Literal(naga::Literal::I32(v)) => Some(*v as u64),
        // Only a float zero is known (as 0): enough to see a texture read at level 0.
        naga::Expression::Literal(naga::Literal::F32(v)) if *v == 0.0 => Some(0),
        naga::Expression::Literal(naga::Literal::Bool(b)) => Some(u64::from(*b)),
        _ => None,
    }
}

fn binary(op: naga::BinaryOperator, l: u64, r: u64) -> Option<u64> {
    use naga::BinaryOperator as B;
    // Arithmetic and order only between values that read the same as i32 and u32 (a
    // negative i32 literal is sign-extended), with results that stay so: sample
    // counts, loop bounds.
    let small = |v: &u64| *v <= i32::MAX as u64;
    let ordered = small(&l) && small(&r);
    match op {
        B::Equal => Some(u64::from(l == r)),
        B::NotEqual => Some(u64::from(l != r)),
        B::LogicalAnd => Some(u64::from(l != 0 && r != 0)),
        B::LogicalOr => Some(u64::from(l != 0 || r != 0)),
        _ if !ordered => None,
        B::Less => Some(u64::from(l < r)),
        B::LessEqual => Some(u64::from(l <= r)),
        B::Greater => Some(u64::from(l > r)),
        B::GreaterEqual => Some(u64::from(l >= r)),
        B::Add => Some(l + r).filter(small),
        B::Subtract => l.checked_sub(r),
        B::Multiply => Some(l * r).filter(small),
        B::Divide => l.checked_div(r),
        B::Modulo => l.checked_rem(r),
        _ => None,
    }
}
