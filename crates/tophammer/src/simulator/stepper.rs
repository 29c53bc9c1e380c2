//! The stepper of the coupled drill: scratch only (the circuits' integrator work space, the
//! re-projected string models, the quiet-span tables, the bit end's unit response, row
//! buffers). It can be dropped and rebuilt at any time without changing a result: everything
//! that changes is in [`DrillState`].
//!
//! One exchange interval reads as its stages ([`Stepper::begin_interval`], then
//! [`Stepper::finish_interval`]):
//!
//! ```text
//! plant  = read the circuits' outputs, the depth and the rock under the bit
//! follow the rock's boundary (re-projection of the string model when it moved)
//! sensors observe the plant                               (begin_interval: PlantReading)
//! -- the commands of the interval are chosen (schedules, a controller, a user) --
//! loads  = the rock's force on the feed and torque on the motor, held over H
//! observers see the interval
//! circuits advance over H
//! string and percussion take H / dt steps (quiet spans from held-step tables)
//! ```

use std::collections::HashMap;
use std::sync::Arc;

use super::observer::{gauge_channel, IntervalView, MotionRow, Observer};
use super::state::{EnergyBalance, Projection, ProjectionKey, RunTotals};
use super::{Drill, StateOf};
use crate::control::{CommandValues, Measurements};
use crate::drill_string::{SpanVisitor, StringInputs, StringModel};
use crate::error::SimError;
use crate::hammer::{contact_step, DrillEnd, Piston};
use crate::hydraulics::circuits::{
    FeedCircuit, FeedInputs, FeedOutputs, RotationCircuit, RotationInputs, RotationOutputs,
};
use crate::percussion::PercussionHold;
use crate::record::StopFlag;
use crate::rock::{BitEnd, BitState, ContactLaw, RockContact, RockInputs, RockProperties};
use crate::stress_wave::{BlowAnalyser, BlowEnergies};

/// The longest quiet span evaluated from one table of held steps, in string steps: 128 steps
/// of the paper's model are about 0.4 MB of tables per output row set.
const HELD_STEPS_MAX: u64 = 128;
/// The longest quiet span with a bit force from the boundary's remainder: its outputs at step
/// `k` of the span add `k` products, and the span's end `k` vector updates of the state, so
/// spans of about 32 steps cost least.
const HELD_REMAINDER_MAX: u64 = 32;
/// Re-projected models kept; the cache (and the state's list) start anew beyond it.
const PROJECTIONS_MAX: usize = 256;
/// String steps between two looks at the stop flag inside an interval.
const STOP_CHECK_STEPS: u64 = 1 << 16;
/// Bound on the bit's displacement from the rock surface \[m\]: 300 times the static
/// compression of the paper's boundary under its feed force (0.17 mm); beyond it there is no
/// rock under the bit to speak of (a boundary stiffness of zero, a runaway).
const MAX_BIT_DISPLACEMENT: f64 = 0.05;

/// Exchange intervals between two checks of the energy balance (the string's energy costs
/// a pass over its modes with allocation): 1 ms at the default `H`.
const BALANCE_INTERVALS: u64 = 10;
/// Tolerance of the energy balance's check, relative to the work done: the rock work is the
/// trapezoid of `f_c v_b` at the string's steps (its error is of the order of
/// `(ω dt)^2 / 12` of the work at the bit's frequencies, measured below 1e-6 of the work on
/// the paper scenario, docs/model.md "Energy balance"); a fault creates far more.
const BALANCE_TOLERANCE: f64 = 1e-4;

/// Bound on the gauge strain: four times the yield strain of drill-rod steel (about 1 GPa).
const MAX_STRAIN: f64 = 0.02;
/// Bound on the feed speed \[m/s\]: 120 m/min, far beyond any feed.
const MAX_FEED_SPEED: f64 = 2.0;
/// Bound on the rotation speed \[rad/s\]: about 4800 rpm.
const MAX_ROTATION_SPEED: f64 = 500.0;

/// The plant at an exchange-interval start ([`Stepper::begin_interval`]).
#[derive(Debug, Clone)]
pub struct PlantReading {
    /// Feed circuit outputs.
    pub feed: FeedOutputs,
    /// Rotation circuit outputs.
    pub rotation: RotationOutputs,
    /// Hole depth: the deepest point reached \[m\].
    pub depth_m: f64,
    /// Whether the bit is on the hole bottom (the feed not retracted above it).
    pub on_bottom: bool,
    /// The rock under the bit.
    pub rock: RockProperties,
    /// The true values the sensors were offered.
    pub measurements: Measurements,
}

/// The loads of an interval on the string, held over it: the feed force at the drill end
/// \[N\], the rock's axial `(k, d)` under the bit \[N/m, N s/m\], the percussion's hold, and
/// the string frame's advance per string step \[m\] (the feed's over the interval, in a
/// ground-fixed rock; 0 otherwise).
#[derive(Debug, Clone, Copy)]
struct IntervalLoads {
    f_rock: f64,
    rock: (f64, f64),
    hold: PercussionHold,
    frame_step: f64,
}

/// The string rows the coupled loop evaluates.
#[derive(Debug, Clone)]
struct Rows {
    /// Bit displacement, bit velocity, drill-end displacement.
    ub: usize,
    vb: usize,
    xd: usize,
    /// The gauges' strain and stress, in the strain group's order.
    gauges: Vec<usize>,
}

/// The stepper of a [`Drill`] on string model `S` (see the module docs).
pub struct Stepper<S: StringModel, L: ContactLaw = RockContact> {
    feed: FeedCircuit,
    rotation: RotationCircuit,
    /// The model in force, and the state's projection it stands for.
    string: Arc<S>,
    projection: Option<ProjectionKey>,
    cache: HashMap<ProjectionKey, Arc<S>>,
    bit: BitEnd<S::State, L>,
    /// Quiet-span tables of the model in force (every row at every step: the peaks and the
    /// strain bound see every step).
    held: Option<S::Held>,
    rows: Rows,
    /// Row buffers of a step: the rows evaluated and their values.
    obs_rows: Vec<usize>,
    obs: Vec<f64>,
    /// A strain-group row.
    fast: Vec<f64>,
    n_sub: u64,
    /// The string step at which a run ends (`u64::MAX`: none): its last interval is cut
    /// there ([`Stepper::end_at`]).
    end_step: u64,
    /// The string at rest, for the truncated modes' static energy of the energy balance.
    zero: S::State,
    /// `R`: the static flexibility of the truncated modes of the model in force, drill-end
    /// and bit-end displacements per unit drill-end and bit-end force \[m/N\].
    static_flex: [[f64; 2]; 2],
    /// The drill end's unit response of the model in force (with a piston or a damper).
    drill_end: Option<DrillEnd<S::State>>,
}

impl<S: StringModel, L: ContactLaw> Stepper<S, L> {
    /// A stepper for `drill` (its circuits' integrators, the base string model).
    pub fn new(drill: &Drill<S, L>) -> Result<Self, SimError> {
        let base = drill.base_string();
        let out = |n: &str| base.output_index(n).expect("standard output of the string");
        let n_gauges = drill.gauge_count();
        let mut gauges = Vec::with_capacity(2 * n_gauges);
        for i in 0..n_gauges {
            for q in ["strain", "stress"] {
                gauges.push(out(&gauge_channel(i, q)));
            }
        }
        let rows = Rows {
            ub: out("string.bit.displacement"),
            vb: out("string.bit.velocity"),
            xd: out("string.drill_end.displacement"),
            gauges,
        };
        // rows evaluated with each step: ub, vb, [xd], the gauges
        let mut obs_rows = vec![rows.ub, rows.vb, rows.xd];
        obs_rows.extend_from_slice(&rows.gauges);
        let n_obs = obs_rows.len();
        let n_sub = (drill.coupling.exchange_period_s / base.dt()).round() as u64;
        Ok(Self {
            feed: FeedCircuit::new(drill.hydraulics.feed.clone())?,
            rotation: RotationCircuit::new(drill.hydraulics.rotation.clone())?,
            bit: BitEnd::new(drill.contact.clone(), base.as_ref()),
            string: base.clone(),
            projection: None,
            cache: HashMap::new(),
            held: None,
            obs_rows,
            obs: vec![0.0; n_obs],
            fast: vec![0.0; rows.gauges.len() + 2 + drill.motion_channels()],
            rows,
            n_sub,
            end_step: u64::MAX,
            zero: base.zero_state(),
            static_flex: [[0.0; 2]; 2],
            drill_end: (drill.piston.is_some() || drill.damper.is_some())
                .then(|| DrillEnd::new(base.as_ref())),
        })
        .map(|mut s| {
            s.static_flex = s.static_flexibility();
            s
        })
    }

    /// The string model in force.
    pub fn string(&self) -> &S {
        &self.string
    }

    /// Ends the intervals at `t_end_s` \[s\] (rounded to a string step): an interval that
    /// would pass it is cut there, so a run stops at its duration when the exchange period
    /// does not divide it.
    pub fn end_at(&mut self, t_end_s: f64) {
        self.end_step = (t_end_s / self.string.dt()).round() as u64;
    }

    /// Makes the stepper's model the one `state` says is in force, and its quiet-span
    /// tables (rebuilt only when it changed).
    pub(crate) fn sync(
        &mut self,
        drill: &Drill<S, L>,
        state: &StateOf<S, L>,
    ) -> Result<(), SimError> {
        if state.projection != self.projection {
            let model = match state.projection {
                None => drill.base_string().clone(),
                Some(key) => self.projected(drill, state, key)?,
            };
            self.set_model(model, state.projection);
        }
        if self.held.is_none() {
            self.held = self.held_tables(drill);
        }
        Ok(())
    }

    /// The model of projection `key` of `state`: from the cache, or built anew from the
    /// boundary the state recorded for it.
    fn projected(
        &mut self,
        drill: &Drill<S, L>,
        state: &StateOf<S, L>,
        key: ProjectionKey,
    ) -> Result<Arc<S>, SimError> {
        if let Some(m) = self.cache.get(&key) {
            return Ok(m.clone());
        }
        let p = state
            .projections
            .iter()
            .find(|p| p.key == key)
            .ok_or_else(|| {
                SimError::State(format!(
                    "the state's string model {key:?} is not among its projections"
                ))
            })?;
        let m = Arc::new(drill.base_string().with_boundary(&p.boundary)?);
        self.cache.insert(key, m.clone());
        Ok(m)
    }

    fn set_model(&mut self, model: Arc<S>, key: Option<ProjectionKey>) {
        self.string = model;
        self.projection = key;
        self.bit.set_model(self.string.as_ref());
        if let Some(e) = self.drill_end.as_mut() {
            e.set_model(self.string.as_ref());
        }
        self.held = None;
        self.static_flex = self.static_flexibility();
    }

    /// `R` of the model in force (its outputs' feedthrough of unit inputs at rest).
    fn static_flexibility(&self) -> [[f64; 2]; 2] {
        let unit = |d: f64, b: f64| StringInputs {
            drill_axial_force_n: d,
            bit_axial_force_n: b,
            ..Default::default()
        };
        let x = |inp: &StringInputs, row| self.string.output(&self.zero, inp, row);
        let (d, b) = (unit(1.0, 0.0), unit(0.0, 1.0));
        let (xd, ub) = (self.rows.xd, self.rows.ub);
        [[x(&d, xd), x(&b, xd)], [x(&d, ub), x(&b, ub)]]
    }

    /// The quiet-span tables of the model in force, if quiet spans are on for `drill`.
    fn held_tables(&self, drill: &Drill<S, L>) -> Option<S::Held> {
        let n_held = self.n_sub.min(HELD_STEPS_MAX) as usize;
        // the damper is solved at every step (a linear law of a user's on a ground-fixed rock)
        if !drill.quiet_spans() {
            return None;
        }
        let mut rows = vec![self.rows.ub, self.rows.vb];
        rows.extend_from_slice(&self.rows.gauges);
        self.string.held_steps(&rows, n_held, true)
    }

    /// The first stages of an interval: the plant's outputs, the runaway bounds, the rock
    /// under the bit, the string model for its boundary (re-projected if it moved beyond
    /// `drilling.boundary_update_rel`), and the sensors' sample of the true measurements.
    pub fn begin_interval(
        &mut self,
        drill: &Drill<S, L>,
        state: &mut StateOf<S, L>,
    ) -> Result<PlantReading, SimError> {
        let t = state.t;
        let (fin, rin) = &state.circuit_inputs;
        let feed = self.feed.outputs(&state.feed, fin);
        let rotation = self.rotation.outputs(&state.rotation, rin);
        let (depth_m, on_bottom) = if drill.ground_fixed() {
            // the rock fixed in the ground: the law's bottom, the string's frame at the feed
            let bottom = drill
                .contact
                .crater(&state.bit.memory)
                .map_or(0.0, |c| c.bottom_m);
            state.hole_depth_m = drill.coupling.initial_depth_m + bottom;
            state.bit.frame_m = feed.position - state.x0;
            (state.hole_depth_m, state.feed_load.contact_n > 0.0)
        } else {
            let bit_depth_m = drill.coupling.initial_depth_m + (feed.position - state.x0);
            hole_bottom(&mut state.hole_depth_m, bit_depth_m)
        };
        check_bounds(feed.velocity, rotation.speed, t)?;
        let rock = drill.profile.at(depth_m, t);
        self.follow_boundary(drill, state, &rock)?;
        let measurements = self.measure(state, &feed, &rotation, depth_m);
        let tol = 0.5 * self.string.dt();
        drill
            .sensors
            .observe(&mut state.sensors, &measurements, tol);
        Ok(PlantReading {
            feed,
            rotation,
            depth_m,
            on_bottom,
            rock,
            measurements,
        })
    }

    /// Re-projects the string model when the rock's axial `k` or `d` differs from the model's
    /// by more than `drilling.boundary_update_rel` (the models cached by their key on a
    /// logarithmic grid); the state carries over.
    fn follow_boundary(
        &mut self,
        drill: &Drill<S, L>,
        state: &mut StateOf<S, L>,
        rock: &RockProperties,
    ) -> Result<(), SimError> {
        let rel_max = drill.coupling.boundary_update_rel;
        let (k_now, d_now) = (
            rock.boundary.k_axial_n_per_m,
            rock.boundary.d_axial_n_s_per_m,
        );
        let model_b = self.string.boundary();
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1.0);
        if rel(k_now, model_b.k_axial_n_per_m) <= rel_max
            && rel(d_now, model_b.d_axial_n_s_per_m) <= rel_max
        {
            return Ok(());
        }
        let q = |v: f64| (v.max(1.0).ln() / rel_max).round() as i64;
        let key = (q(k_now), q(d_now));
        if !state.projections.iter().any(|p| p.key == key) {
            if state.projections.len() >= PROJECTIONS_MAX {
                state.projections.clear();
                self.cache.clear();
            }
            state.projections.push(Projection {
                key,
                boundary: rock.boundary,
            });
        }
        let next = self.projected(drill, state, key)?;
        state.string = next.transfer_state(&self.string, &state.string);
        self.set_model(next, Some(key));
        self.held = self.held_tables(drill);
        state.projection = Some(key);
        state.totals.boundary_updates += 1;
        Ok(())
    }

    /// The true measurements at the interval start.
    fn measure(
        &self,
        state: &StateOf<S, L>,
        fo: &FeedOutputs,
        ro: &RotationOutputs,
        depth_m: f64,
    ) -> Measurements {
        let last_wave = last_wave(state.waves.as_ref());
        // the wave figures of the noisy gauge, if the sensors have noise
        let sensed = state
            .sensed_waves
            .as_ref()
            .and_then(BlowAnalyser::last)
            .copied()
            .unwrap_or(last_wave);
        let strain = match self.rows.gauges.first() {
            Some(&i) => self.string.output(&state.string, &state.string_inputs, i),
            None => 0.0,
        };
        let (q_perc, p_perc) = state.last_commands.map_or((0.0, 0.0), |c| {
            (c.percussion_flow_m3_per_s, c.percussion_pressure_pa)
        });
        Measurements {
            t: state.t,
            gauge_strain: strain,
            feed_pressure_a_pa: fo.section.p_a,
            feed_pressure_b_pa: fo.section.p_b,
            feed_supply_pressure_pa: fo.section.p_s,
            feed_flow_a_m3_per_s: fo.section.q_a,
            feed_position_m: fo.position,
            feed_velocity_m_per_s: fo.velocity,
            rotation_pressure_a_pa: ro.section.p_a,
            rotation_pressure_b_pa: ro.section.p_b,
            rotation_supply_pressure_pa: ro.section.p_s,
            rotation_flow_a_m3_per_s: ro.section.q_a,
            rotation_speed_rad_per_s: ro.speed,
            depth_m,
            percussion_flow_m3_per_s: q_perc,
            percussion_pressure_pa: p_perc,
            wave_blows: state.waves.as_ref().map_or(0, BlowAnalyser::completed),
            reflected_wave_fraction: sensed.reflected_fraction(),
            reflected_tension_fraction: sensed.tension_fraction(),
            incident_wave_energy_j: sensed.incident_j,
        }
    }

    /// The last stages of an interval with the commands `cmds`: the rock's loads, the
    /// observers, the circuits over `H`, then the string and the percussion. Returns `false`
    /// if `stop` was raised inside the interval's string steps (looked at every 65 536 steps):
    /// the state is then part-way through the interval, at its last whole string step.
    pub fn finish_interval(
        &mut self,
        drill: &Drill<S, L>,
        state: &mut StateOf<S, L>,
        plant: &PlantReading,
        cmds: &CommandValues,
        obs: &mut impl Observer,
        stop: Option<&StopFlag>,
    ) -> Result<bool, SimError> {
        let (fo, ro) = (&plant.feed, &plant.rotation);
        let (q_perc, p_perc) = (cmds.percussion_flow_m3_per_s, cmds.percussion_pressure_pa);
        state.last_commands = Some(*cmds);
        // the rock's loads, held over the interval
        let rin = RockInputs {
            q_perc_m3_per_s: q_perc,
            p_perc_pa: p_perc,
            feed_dp_pa: fo.section.p_a - fo.section.p_b,
            motor_torque_n_m: ro.torque,
        };
        // off the hole bottom the rock neither resists the feed nor loads the rotation; on a
        // ground-fixed rock the feed carries the bit's contact force
        let (mut f_rock, t_rock) = if plant.on_bottom {
            (
                if drill.ground_fixed() {
                    0.0 // set below: the damper's mean
                } else {
                    drill
                        .rock
                        .feed_resisting_force_n(fo.velocity.max(0.0), &rin, &plant.rock)
                },
                drill.rock.rotation_load_n_m(
                    ro.speed,
                    (ro.torque, self.rotation_hold_gain(drill)),
                    &rin,
                    &plant.rock,
                ),
            )
        } else {
            (0.0, 0.0)
        };
        // on a ground-fixed rock the damper carries the feed force to the string, step by
        // step; the feed carries its mean and the hammer's reaction
        let f_string = if drill.ground_fixed() {
            f_rock = state.feed_load.feed_force_n();
            0.0
        } else {
            f_rock
        };
        let fin = FeedInputs {
            valve_command: cmds.feed_valve,
            requested_supply_pressure_pa: cmds.feed_supply_pressure_pa,
            external_force_n: f_rock,
        };
        let rin_h = RotationInputs {
            valve_command: cmds.rotation_valve,
            requested_supply_pressure_pa: cmds.rotation_supply_pressure_pa,
            load_torque_nm: t_rock,
        };
        obs.interval(&IntervalView {
            t: state.t,
            depth_m: plant.depth_m,
            feed: fo,
            rotation: ro,
            feed_rock_force_n: f_rock,
            rock_torque_n_m: t_rock,
            percussion: (q_perc, p_perc),
            blows: state.percussion.blows,
            rock: &plant.rock,
            last_wave: last_wave(state.waves.as_ref()),
        })?;
        let tot = &mut state.totals;
        tot.peak_feed_pressure_pa = tot.peak_feed_pressure_pa.max(fo.section.p_a);
        tot.peak_rotation_pressure_pa = tot.peak_rotation_pressure_pa.max(ro.section.p_a);
        tot.rotation_samples += 1;
        tot.rotation_speed_sum += ro.speed;
        tot.rotation_speed_sq_sum += ro.speed * ro.speed;
        steady_sample(
            tot,
            drill.coupling.steady_state_from_s,
            state.t,
            plant,
            ro.speed,
        );
        state.circuit_inputs = (fin, rin_h);
        // the circuits, to the next interval end (or the run's end)
        let dt = self.string.dt();
        let n_steps = self.interval_steps(state);
        let t_next = (S::steps_taken(&state.string) + n_steps) as f64 * dt;
        state.totals.percussion_hydraulic_j += p_perc * q_perc * (t_next - state.t);
        self.feed.advance(&mut state.feed, t_next, &fin)?;
        self.rotation.advance(&mut state.rotation, t_next, &rin_h)?;
        let frame_step = if drill.ground_fixed() {
            let x1 = self.feed.outputs(&state.feed, &fin).position;
            (x1 - fo.position) / n_steps as f64
        } else {
            0.0
        };
        // the string and the percussion
        let loads = IntervalLoads {
            f_rock: f_string,
            rock: (
                plant.rock.boundary.k_axial_n_per_m,
                plant.rock.boundary.d_axial_n_s_per_m,
            ),
            hold: drill.percussion.hold(q_perc, p_perc, dt),
            frame_step,
        };
        let whole = self.advance_string(drill, state, &loads, n_steps, obs, stop)?;
        if whole && drill.ground_fixed() {
            let tau = drill.rock.params.feed_load_time_constant_s;
            let h = n_steps as f64 * dt;
            state.feed_load.end_interval(n_steps, h / tau);
        }
        check_bit(state.bit.u, t_next)?;
        self.add_feed_work(state, f_string);
        if whole {
            state.interval += 1;
            state.t = t_next;
            if state.interval % BALANCE_INTERVALS == 0
                || S::steps_taken(&state.string) >= self.end_step
            {
                self.check_energy_balance(state)?;
            }
        }
        Ok(whole)
    }

    /// `J/H` \[N m s/rad\]: the torque per unit speed that stops the rotating inertia within an
    /// exchange interval (the stick-slip law's hold).
    fn rotation_hold_gain(&self, drill: &Drill<S, L>) -> f64 {
        drill.hydraulics.rotation.motor.inertia_kg_m2 / drill.coupling.exchange_period_s
    }

    /// The string steps of the next interval: to the next multiple of `H` (the interval
    /// grid), or to the run's end if that comes first.
    fn interval_steps(&self, state: &StateOf<S, L>) -> u64 {
        let now = S::steps_taken(&state.string);
        let grid = (now / self.n_sub + 1) * self.n_sub;
        grid.min(self.end_step.max(now + 1)) - now
    }

    /// The feed force's work on the drill end over the interval, `F_rock Δx_d` (held over it,
    /// so exact for the string's steps).
    fn add_feed_work(&self, state: &mut StateOf<S, L>, f_rock: f64) {
        let x = self
            .string
            .output(&state.string, &state.string_inputs, self.rows.xd);
        let tot = &mut state.totals;
        tot.feed_work_j += f_rock * (x - tot.drill_end_m);
        tot.drill_end_m = x;
    }

    /// Updates the energy balance (`state.totals.balance`) and checks it: the Rayleigh
    /// dissipation, what the work done on the string leaves after the rock's work and the
    /// string's energy, must not decrease (energy created from nothing: a numerical fault).
    /// Allocates (the string's energy): every 10 exchange intervals. Checked under
    /// the linear contact law only (see the body).
    pub fn check_energy_balance(&self, state: &mut StateOf<S, L>) -> Result<(), SimError> {
        let inp = &state.string_inputs;
        let Some(stored) = self.string.stored_energy_j(&state.string, inp) else {
            return Ok(());
        };
        // the rock's spring is the rock's (its energy is in the rock work); the truncated
        // modes hold the static energy of the inputs, (F_d x_d,s + F_b u_b,s) / 2
        let k_m = self.string.boundary().k_axial_n_per_m;
        let u_b = state.bit.u;
        let static_x = |row: usize| self.string.output(&self.zero, inp, row);
        let truncated = 0.5
            * (inp.drill_axial_force_n * static_x(self.rows.xd)
                + inp.bit_axial_force_n * static_x(self.rows.ub));
        let string_energy_j = stored - 0.5 * k_m * u_b * u_b + truncated;
        let tot = &mut state.totals;
        let work_in = tot.percussion_work_j + tot.feed_work_j;
        let next = EnergyBalance {
            t_s: state.t,
            string_energy_j,
            rayleigh_dissipation_j: work_in
                - tot.rock_work_j
                - string_energy_j
                - tot.static_correction_loss_j,
        };
        let prev = tot.balance;
        tot.balance = next;
        // the implicit laws' correction holds over each step a force solved at its end: at
        // each lift-off and landing it does work of order dt that the trapezoid of the rock
        // work does not see (0.2 J in 1 ms after a blow on stress_wave.toml; without damping
        // 127 J of 600 J over 30 ms there, and the bound dt/2 |dF| (|v_n| + |v_n+1|) summed
        // over the steps is 626 J: too loose to check with), so the balance is reported there
        // but checked under the linear law only
        if !self.bit.law().is_linear() {
            return Ok(());
        }
        check_balance(&prev, &next, work_in.abs() + tot.rock_work_j.abs())
    }

    /// The string's `n_steps` steps of an interval (`H / dt`, fewer at the run's end) with the
    /// feed force `f_rock` at the drill end and the percussion `hold`: each step evaluates the
    /// bit motion and boundary force (energy accounting), the drill-end displacement while the
    /// percussion force acts, and the gauges (the peaks and the strain bound see every step;
    /// `obs` gets the rows it wants); quiet spans come from the held-step tables. Returns
    /// `false` if `stop` was raised before the interval's last step.
    fn advance_string(
        &mut self,
        drill: &Drill<S, L>,
        state: &mut StateOf<S, L>,
        loads: &IntervalLoads,
        n_steps: u64,
        obs: &mut impl Observer,
        stop: Option<&StopFlag>,
    ) -> Result<bool, SimError> {
        let rock = loads.rock;
        let dt = self.string.dt();
        let ts = S::steps_taken(&state.string) as f64 * dt;
        if S::steps_taken(&state.string) == 0 && obs.string_row_due(ts) {
            // the row of the initial state, once: the steps below record the states they
            // reach, so at a later interval's start this state's row is already out (a
            // second copy fed an every-row observer one sample twice per interval: the
            // estimator in the loop read a signal stretched by dt/H, docs/model/estimator.md)
            let n = self.rows.gauges.len();
            let (st, inp) = (&state.string, &state.string_inputs);
            self.string
                .outputs_of(st, inp, &self.rows.gauges, &mut self.fast[..n]);
            let u = self.string.output(st, inp, self.rows.ub);
            let v = self.string.output(st, inp, self.rows.vb);
            self.fast[n] = self.bit.forces_at(&state.bit, (u, v), rock).rock_force_n;
            self.fast[n + 1] = state.percussion_force_n;
            let xd = self.string.output(st, inp, self.rows.xd);
            self.motion_row(drill, state, xd);
            check_string_row(ts, &self.fast, n, &mut state.totals.peak_gauge_stress_pa)?;
            obs.string_row(ts, &self.fast)?;
        }
        let mut j = 0;
        let mut next_look = STOP_CHECK_STEPS;
        while j < n_steps {
            if j >= next_look {
                next_look = j + STOP_CHECK_STEPS;
                if stop.is_some_and(StopFlag::is_stop_requested) {
                    return Ok(false);
                }
            }
            if let Some(m) = self.quiet_span(drill, state, loads, n_steps - j, obs)? {
                j += m as u64;
                continue;
            }
            j += 1;
            self.stepped_step(drill, state, loads, obs)?;
        }
        Ok(true)
    }

    /// A quiet span from the state on, if one of at least two steps fits in the `left` steps
    /// of the interval: no percussion force, no wave window open, the linear contact law (so
    /// the bit force is the boundary's remainder, linear in the bit's motion), the drill-end
    /// force the held feed force. Returns its length.
    fn quiet_span(
        &mut self,
        drill: &Drill<S, L>,
        state: &mut StateOf<S, L>,
        loads: &IntervalLoads,
        left: u64,
        obs: &mut impl Observer,
    ) -> Result<Option<usize>, SimError> {
        let IntervalLoads {
            f_rock, rock, hold, ..
        } = *loads;
        let Some(held) = self.held.as_mut() else {
            return Ok(None);
        };
        if state
            .piston
            .as_ref()
            .is_some_and(|h| Piston::in_play(&h.piston))
        {
            return Ok(None);
        }
        // on the model's own rock the bit force is zero (BitEnd::input)
        let model_rock = self.bit.on_model_rock(rock);
        // a span with the boundary's remainder costs a product per earlier step of the span
        // at each step: shorter spans
        let longest = if model_rock {
            HELD_STEPS_MAX
        } else {
            HELD_REMAINDER_MAX
        };
        // as the stepped path's `f_perc + f_rock` with no percussion force
        let inputs = StringInputs {
            drill_axial_force_n: 0.0 + f_rock,
            ..Default::default()
        };
        let tables_max = self.string.quiet_span_max(held, &state.string, &inputs) as u64;
        let max = left.min(tables_max).min(longest) as usize;
        if max < 2 {
            return Ok(None);
        }
        // the quiet steps: the percussion, stepped on a copy of its state, gives no force
        // and no wave window wants the gauge's strain
        let dt = self.string.dt();
        let step0 = S::steps_taken(&state.string);
        let mut pc = state.percussion.clone();
        let mut m = 0;
        let windows = [state.waves.as_ref(), state.sensed_waves.as_ref()];
        while m < max {
            let step = step0 + m as u64;
            if windows.iter().flatten().any(|w| w.wants(step)) {
                break;
            }
            let mut trial = pc.clone();
            if drill
                .percussion
                .force_held(&mut trial, step as f64 * dt, dt, &hold)
                != 0.0
            {
                break;
            }
            pc = trial;
            m += 1;
        }
        if m < 2 {
            return Ok(None);
        }
        state.percussion = pc;
        let bit0 = (!model_rock).then(|| self.bit.input(&state.bit, rock));
        let first = StringInputs {
            bit_axial_force_n: bit0.unwrap_or(0.0),
            ..inputs
        };
        state.totals.static_correction_loss_j +=
            static_loss(&self.static_flex, &state.string_inputs, &first);
        let r_bit = self.static_flex[1][1];
        let n = self.rows.gauges.len();
        let mut visit = QuietVisitor {
            bit: &self.bit,
            bit_state: &mut state.bit,
            rock,
            dt,
            totals: &mut state.totals,
            fast: &mut self.fast,
            n,
            obs,
            ts: 0.0,
            fb: 0.0,
            due: false,
            every: true,
            r_bit,
            bit_last: first.bit_axial_force_n,
            bit_next: first.bit_axial_force_n,
        };
        let last = self
            .string
            .quiet_span(held, &mut state.string, m, &inputs, bit0, &mut visit)?;
        state.string_inputs = StringInputs {
            bit_axial_force_n: last,
            ..inputs
        };
        state.percussion_force_n = 0.0;
        if state.blow_drill_end_m.take().is_some() {
            state.totals.end_blow();
        }
        state.totals.held_steps += m as u64;
        Ok(Some(m))
    }

    /// The work terms of a step that ended at `w`: the percussion's on the drill end (and the
    /// piston's contact loss) while a blow is on, the rock's on the bit, the damper's on the
    /// shank (the feed's work on the string).
    fn account_work(
        string: &S,
        drill: &Drill<S, L>,
        state: &mut StateOf<S, L>,
        w: &StepWork,
        dt: f64,
    ) {
        if w.blow {
            let x_prev = state.blow_drill_end_m.unwrap_or(w.xd);
            if let Some(h) = state.piston.as_mut() {
                // the piston gives up F v_p dt, the string receives F dx_d
                h.contact_loss_j += w.piston_work - w.f_perc * (w.xd - x_prev);
            }
            state.totals.blow_step(w.f_perc * (w.xd - x_prev));
            state.blow_drill_end_m = Some(w.xd);
        } else if state.blow_drill_end_m.take().is_some() {
            state.totals.end_blow();
        }
        if drill.ground_fixed() {
            // a displacement law: the trapezoid in the bit's displacement
            let fu = (w.fb, state.bit.u);
            state.totals.rock_step_in_u(fu, w.tensile, dt);
        } else {
            let last = state.totals.rock_power_last_w;
            let r = string.rock_work_step(w.fb, state.bit.v, last);
            state.totals.rock_step_with(r, w.tensile, dt);
        }
        if let Some(f_damper) = w.f_damper {
            // the damper's work on the shank, F_d Δx_d (the feed's work on the string)
            let fl = &mut state.feed_load;
            let dw = f_damper * (w.xd - fl.drill_end_m);
            fl.damper_work_j -= dw;
            state.totals.feed_work_j += dw;
            (fl.drill_end_m, fl.damper_n) = (w.xd, f_damper);
            fl.step(w.fb, w.f_perc, f_damper);
        }
    }

    /// The motion channels of the string row ([`MotionRow`], those after the forces in
    /// `fast`), with `xd` the drill end's displacement in the string's frame \[m\].
    fn motion_row(&mut self, drill: &Drill<S, L>, state: &StateOf<S, L>, xd: f64) {
        let k = self.fast.len() - self.rows.gauges.len() - 2;
        let r = state.bit.frame_m;
        let m = MotionRow {
            bit: r + state.bit.u,
            hole_bottom: drill
                .contact
                .crater(&state.bit.memory)
                .map_or(0.0, |c| c.bottom_m),
            shank: r + xd,
            body: r,
            piston: r + state.piston.as_ref().map_or(0.0, |h| h.piston.face_m),
        };
        let n = self.fast.len() - k;
        self.fast[n..].copy_from_slice(&m.values()[..k]);
    }

    /// The piston's force to step with (its contact is solved after the step): it strikes
    /// when the percussion started a blow in this step (its count passed `blows`), at the
    /// velocity of the blow's amplitude `amplitude_n` \[N\], from the drill end where it is
    /// (the last play, if still on, ends: its energy counts as returned); the guess is the
    /// last step's force (0 at a strike).
    fn piston_guess(
        &self,
        drill: &Drill<S, L>,
        p: &Piston,
        state: &mut StateOf<S, L>,
        blows: u64,
        amplitude_n: f64,
    ) -> f64 {
        let in_play = state
            .piston
            .as_ref()
            .is_some_and(|h| Piston::in_play(&h.piston));
        if state.percussion.blows == blows {
            return if in_play {
                state.percussion_force_n
            } else {
                0.0
            };
        }
        let x = self
            .string
            .output(&state.string, &state.string_inputs, self.rows.xd);
        let Some(h) = state.piston.as_mut() else {
            return 0.0;
        };
        if Piston::in_play(&h.piston) {
            h.returned_j += p.energy_j(&h.piston);
            if state.blow_drill_end_m.take().is_some() {
                state.totals.end_blow();
            }
        }
        let pp = &p.params;
        let v0 = drill.percussion.impact_velocity_m_per_s(
            amplitude_n,
            pp.density_kg_per_m3,
            pp.wave_speed(),
        );
        h.kinetic_in_j += p.strike(&mut h.piston, v0, x);
        h.strikes += 1;
        0.0
    }

    /// One string step with the percussion, the contact law, the wave analysis, the energy
    /// accounting and the row `obs` wants.
    fn stepped_step(
        &mut self,
        drill: &Drill<S, L>,
        state: &mut StateOf<S, L>,
        loads: &IntervalLoads,
        obs: &mut impl Observer,
    ) -> Result<(), SimError> {
        let IntervalLoads {
            f_rock,
            rock,
            hold,
            frame_step,
        } = *loads;
        let dt = self.string.dt();
        let step = S::steps_taken(&state.string);
        let ts = step as f64 * dt;
        let blows = state.percussion.blows;
        let f_table = drill
            .percussion
            .force_held(&mut state.percussion, ts, dt, &hold);
        if state.percussion.blows != blows {
            // a blow starts in this step: the craters so far are the earlier blows'
            if let Some(c) = self.bit.law().crater(&state.bit.memory) {
                state.totals.craters_at_blow = (state.percussion.blows, c);
            }
        }
        // with a piston: the force is its contact's, solved after the step from this guess
        let mut f_perc = match drill.piston.as_ref() {
            Some(p) => self.piston_guess(drill, p, state, blows, hold.amplitude_n),
            None => f_table,
        };
        let blow = match state.piston.as_ref() {
            Some(h) => Piston::in_play(&h.piston),
            None => f_perc != 0.0,
        };
        state.percussion_force_n = f_perc;
        let rows = &self.rows;
        if blow && state.blow_drill_end_m.is_none() {
            // drill-end displacement at the start of the blow's first step (the inputs of the
            // last step still in `string_inputs`)
            let x = self
                .string
                .output(&state.string, &state.string_inputs, rows.xd);
            state.blow_drill_end_m = Some(x);
            for w in state.waves.iter_mut().chain(state.sensed_waves.iter_mut()) {
                w.start_blow(step);
            }
        }
        let old = state.string_inputs;
        let damper = drill.damper.as_ref();
        let f_d = damper.map_or(0.0, |_| state.feed_load.damper_n);
        let inputs = &mut state.string_inputs;
        inputs.drill_axial_force_n = f_perc + f_d + f_rock;
        inputs.bit_axial_force_n = self.bit.input(&state.bit, rock);
        let ts = (step + 1) as f64 * dt;
        let due = obs.string_row_due(ts);
        let mut n_obs = 2;
        let end_step = blow || damper.is_some();
        if end_step {
            self.obs_rows[n_obs] = rows.xd;
            n_obs += 1;
        }
        // the gauges at every step (peaks, strain bound); gauge 0's strain first, for the
        // wave analysis
        let i_rec = n_obs;
        let n = rows.gauges.len();
        self.obs_rows[n_obs..n_obs + n].copy_from_slice(&rows.gauges);
        n_obs += n;
        let i_wave = match state.waves.as_ref() {
            Some(w) if w.wants(step) => Some(i_rec),
            _ => None,
        };
        let (obs_rows, out) = (&self.obs_rows[..n_obs], &mut self.obs[..n_obs]);
        self.string
            .step_observe(&mut state.string, inputs, obs_rows, out);
        let (mut piston_work, mut moved, mut f_damper) = (0.0, false, f_d);
        if let Some(end) = self.drill_end.as_ref().filter(|_| end_step) {
            let (p, h) = (drill.piston.as_ref(), state.piston.as_mut());
            let piston = p.zip(h.map(|h| &mut h.piston)).filter(|_| blow);
            let f_g = f_d + if piston.is_some() { f_perc } else { 0.0 };
            let struck = piston.is_some();
            let dmp = damper.map(|d| (d, state.feed_load.drill_end_m));
            let s = self.string.as_ref();
            let x_u_v = [out[2], out[0], out[1]];
            let hs = contact_step(end, piston, dmp, (s, &mut state.string, inputs), f_g, x_u_v);
            [out[2], out[0], out[1]] = hs.x_u_v;
            moved = hs.force_n + hs.damper_n != f_g;
            f_damper = hs.damper_n;
            if let (true, Some(p), Some(h)) = (struck, p, state.piston.as_mut()) {
                f_perc = hs.force_n;
                state.percussion_force_n = f_perc;
                piston_work = hs.piston.work_out_j;
                if !Piston::in_play(&h.piston) {
                    // the return stroke takes the piston
                    h.returned_j += p.energy_j(&h.piston);
                }
            }
        }
        // the frame where the step ends (moved with the feed in a ground-fixed rock)
        state.bit.frame_m += frame_step;
        let (cf, corrected) = self.bit.after_step(
            self.string.as_ref(),
            &mut state.string,
            inputs,
            &mut state.bit,
            rock,
            (out[0], out[1]),
        );
        state.totals.static_correction_loss_j += static_loss(&self.static_flex, &old, inputs);
        if corrected || moved {
            // the contact law moved the state: the other outputs anew
            self.string
                .outputs_of(&state.string, inputs, &obs_rows[2..], &mut out[2..]);
        }
        if let Some(i) = i_wave {
            if let Some(w) = state.waves.as_mut() {
                if let Some(e) = w.push(step, out[i]) {
                    obs.blow(ts, &e)?;
                }
            }
            if let Some(w) = state.sensed_waves.as_mut() {
                w.push(step, out[i]);
            }
        }
        let fb = cf.rock_force_n;
        let work = StepWork {
            blow,
            xd: out[2],
            f_perc,
            piston_work,
            f_damper: damper.map(|_| f_damper),
            fb,
            tensile: cf.tensile,
        };
        Self::account_work(self.string.as_ref(), drill, state, &work, dt);
        self.fast[..n].copy_from_slice(&out[i_rec..i_rec + n]);
        self.fast[n] = fb;
        self.fast[n + 1] = f_perc;
        if due && self.fast.len() > n + 2 {
            let xd = if end_step {
                out[2]
            } else {
                let inputs = &state.string_inputs;
                self.string.output(&state.string, inputs, rows.xd)
            };
            self.motion_row(drill, state, xd);
        }
        check_string_row(ts, &self.fast, n, &mut state.totals.peak_gauge_stress_pa)?;
        if due {
            obs.string_row(ts, &self.fast)?;
        }
        Ok(())
    }
}

/// What a string step ended with, for its work terms (`Stepper::account_work`).
struct StepWork {
    /// A blow is on (its force acts on the drill end).
    blow: bool,
    /// x_d: the drill end's displacement at the step's end \[m\].
    xd: f64,
    /// The percussion force over the step \[N\].
    f_perc: f64,
    /// The work the piston gave up over the step \[J\].
    piston_work: f64,
    /// F_d: the damper's force over the step, with a damper \[N\].
    f_damper: Option<f64>,
    /// f_c: the rock's force on the bit at the step's end \[N\].
    fb: f64,
    /// Whether that force is tensile (poor contact).
    tensile: bool,
}

/// The coupled loop's side of a quiet span: the contact law, the energy accounting and the
/// rows the observer wants, step by step.
struct QuietVisitor<'a, St, L: ContactLaw, O> {
    bit: &'a BitEnd<St, L>,
    bit_state: &'a mut BitState<L::Memory>,
    rock: (f64, f64),
    dt: f64,
    totals: &'a mut super::state::RunTotals,
    fast: &'a mut [f64],
    n: usize,
    obs: &'a mut O,
    ts: f64,
    fb: f64,
    due: bool,
    /// Whether the span evaluates the gauges at every step ([`SpanVisitor::rows_every_step`]).
    every: bool,
    /// `R_bb`, the bit force over the last step and the one returned for the next: the
    /// static correction's loss as the bit force changes within the span.
    r_bit: f64,
    bit_last: f64,
    bit_next: f64,
}

impl<St: Clone, L: ContactLaw, O: Observer> SpanVisitor for QuietVisitor<'_, St, L, O> {
    type Error = SimError;

    #[inline]
    fn step(&mut self, _k: usize, step: u64, uv: (f64, f64)) -> Result<(f64, bool), SimError> {
        self.ts = step as f64 * self.dt;
        let cf = self.bit.observe(self.bit_state, uv, self.rock);
        self.fb = cf.rock_force_n;
        if !self.fb.is_finite() {
            // what `check_string_row` finds at a recorded step
            return Err(non_finite(self.ts));
        }
        self.totals
            .rock_step(self.fb * self.bit_state.v, cf.tensile, self.dt);
        self.due = self.obs.string_row_due(self.ts);
        // the bit force over this step is the one returned at the last (the first step's at
        // the span's start)
        let db = self.bit_next - self.bit_last;
        self.totals.static_correction_loss_j += 0.5 * self.r_bit * db * db;
        self.bit_last = self.bit_next;
        self.bit_next = cf.bit_input_n;
        Ok((cf.bit_input_n, self.due || self.every))
    }

    fn row_buffer(&mut self) -> &mut [f64] {
        self.fast
    }

    fn rows_done(&mut self, _k: usize) -> Result<(), SimError> {
        let n = self.n;
        self.fast[n] = self.fb;
        self.fast[n + 1] = 0.0;
        check_string_row(self.ts, self.fast, n, &mut self.totals.peak_gauge_stress_pa)?;
        if self.due {
            self.obs.string_row(self.ts, self.fast)?;
        }
        Ok(())
    }

    /// The gauges at every step only when the rows are recorded at every step (its first two
    /// steps due); else only where recorded, and the span's bounds stand for the other steps
    /// (the peaks and the strain bound see every step).
    fn rows_every_step(&mut self, step0: u64) -> bool {
        let due = |k: u64| self.obs.string_row_due((step0 + k) as f64 * self.dt);
        self.every = due(1) && due(2);
        self.every
    }

    /// The bounds of gauge 0's strain and stress clear the span if no strain in it can pass
    /// [`MAX_STRAIN`] and no stress can be below the peak so far (every value is then finite
    /// too); else every step's gauges are checked.
    fn rows_bounded(&mut self, bounds: &[(f64, f64)]) -> bool {
        let [(ce, re), (cs, rs)] = bounds else {
            return true;
        };
        let clear = ce.abs() + re <= MAX_STRAIN && cs - rs >= self.totals.peak_gauge_stress_pa;
        !clear
    }

    fn rows_checked(&mut self, _k: usize, step: u64) -> Result<(), SimError> {
        let n = self.n;
        let ts = step as f64 * self.dt;
        check_string_row(
            ts,
            &self.fast[..n],
            n,
            &mut self.totals.peak_gauge_stress_pa,
        )
    }
}

/// `Δu^T R Δu / 2` \[J\]: the static correction's loss when the inputs change from `old` to
/// `new`, with `r` the static flexibility `R` (the work `u_new Δx` exceeds the change of the
/// truncated modes' static energy by it).
#[inline]
fn static_loss(r: &[[f64; 2]; 2], old: &StringInputs, new: &StringInputs) -> f64 {
    let dd = new.drill_axial_force_n - old.drill_axial_force_n;
    let db = new.bit_axial_force_n - old.bit_axial_force_n;
    0.5 * (dd * (r[0][0] * dd + r[0][1] * db) + db * (r[1][0] * dd + r[1][1] * db))
}

/// Adds the rotation speed `w` \[rad/s\] of an interval starting at `t` \[s\] to the
/// steady-state window's statistics (from `t_from` \[s\] on), opening the window at its first
/// interval with the hole depth there.
fn steady_sample(tot: &mut RunTotals, t_from: f64, t: f64, plant: &PlantReading, w: f64) {
    if t < t_from {
        return;
    }
    let st = &mut tot.steady;
    st.start.get_or_insert((t, plant.depth_m));
    st.rotation_samples += 1;
    st.rotation_speed_sum += w;
    st.rotation_speed_sq_sum += w * w;
}

/// The energy balance from `prev` to `next`: the Rayleigh dissipation may not decrease by more
/// than [`BALANCE_TOLERANCE`] of `scale` \[J\] (the work done so far).
fn check_balance(prev: &EnergyBalance, next: &EnergyBalance, scale: f64) -> Result<(), SimError> {
    let drop = prev.rayleigh_dissipation_j - next.rayleigh_dissipation_j;
    if drop.is_finite() && drop <= BALANCE_TOLERANCE * scale + 1e-9 {
        return Ok(());
    }
    Err(SimError::Runaway {
        subsystem: "drill_string".into(),
        quantity:
            "energy balance (Rayleigh dissipation W_perc + W_feed - W_rock - E_string - L_static)"
                .into(),
        value: next.rayleigh_dissipation_j,
        limit: format!(
            "its value at t = {} s, {} J, less {BALANCE_TOLERANCE:e} of the work done \
             (dissipation cannot decrease: {drop:.6e} J of energy appeared from nowhere; \
             the string holds {:.6e} J)",
            prev.t_s, prev.rayleigh_dissipation_j, next.string_energy_j
        ),
        t: next.t_s,
        hint: "the string, contact or boundary numerics created energy: check the boundary \
               values and their multipliers, drilling.boundary_update_rel and the time step"
            .into(),
    })
}

/// The hole depth after the bit reached `bit_depth_m` \[m\]: the deepest point so far (a hole
/// does not get shallower), kept in `deepest`; and whether the bit is on the bottom.
fn hole_bottom(deepest: &mut f64, bit_depth_m: f64) -> (f64, bool) {
    *deepest = deepest.max(bit_depth_m);
    (*deepest, bit_depth_m >= *deepest)
}

/// The last blow analysed (zeros before the first).
fn last_wave(waves: Option<&BlowAnalyser>) -> BlowEnergies {
    waves
        .and_then(BlowAnalyser::last)
        .copied()
        .unwrap_or_default()
}

fn check_bounds(v: f64, w: f64, t: f64) -> Result<(), SimError> {
    let hint = "a smaller drilling.exchange_period_s, or check the circuit and rock parameters";
    if v.abs() > MAX_FEED_SPEED {
        return Err(SimError::Runaway {
            subsystem: "feed_circuit".into(),
            quantity: "feed.v".into(),
            value: v,
            limit: format!("+-{MAX_FEED_SPEED} m/s"),
            t,
            hint: hint.into(),
        });
    }
    if w.abs() > MAX_ROTATION_SPEED {
        return Err(SimError::Runaway {
            subsystem: "rotation_circuit".into(),
            quantity: "rotation.speed".into(),
            value: w,
            limit: format!("+-{MAX_ROTATION_SPEED} rad/s"),
            t,
            hint: hint.into(),
        });
    }
    Ok(())
}

/// The bit's displacement `u` \[m\] at `t` \[s\] within [`MAX_BIT_DISPLACEMENT`].
fn check_bit(u: f64, t: f64) -> Result<(), SimError> {
    if u.abs() <= MAX_BIT_DISPLACEMENT {
        return Ok(());
    }
    Err(SimError::Runaway {
        subsystem: "drill_string".into(),
        quantity: "string.bit.displacement".into(),
        value: u,
        limit: format!("+-{MAX_BIT_DISPLACEMENT} m from the rock surface"),
        t,
        hint: "the rock under the bit gives no support: check the boundary's k and its \
               multipliers (a stiffness of zero leaves the string free)"
            .into(),
    })
}

/// A non-finite value of the string's outputs at `t` \[s\].
fn non_finite(t: f64) -> SimError {
    SimError::NonFinite {
        subsystem: "drill_string".into(),
        quantity: "gauge strain".into(),
        value: f64::NAN,
        t,
    }
}

/// Checks a strain-group row with `gauge_rows` gauge channels at `t` (finite, gauge 0's strain within
/// [`MAX_STRAIN`]) and keeps the most compressive gauge-0 stress (`row[1]`) in `peak`.
#[inline]
fn check_string_row(
    t: f64,
    row: &[f64],
    gauge_rows: usize,
    peak: &mut f64,
) -> Result<(), SimError> {
    if !row.iter().all(|v| v.is_finite()) {
        return Err(non_finite(t));
    }
    if gauge_rows == 0 {
        return Ok(());
    }
    if row[0].abs() > MAX_STRAIN {
        return Err(SimError::Runaway {
            subsystem: "drill_string".into(),
            quantity: "string.gauge_0.strain".into(),
            value: row[0],
            limit: format!("+-{MAX_STRAIN} (four times the yield strain of drill steel)"),
            t,
            hint: "check the percussion tables and the boundary values".into(),
        });
    }
    *peak = peak.min(row[1]);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runaway_bounds_name_the_quantity_and_what_to_change() {
        assert!(check_bounds(0.03, 20.0, 0.1).is_ok());
        let e = check_bounds(-3.0, 20.0, 0.25).unwrap_err().to_string();
        assert!(
            e.contains("feed.v")
                && e.contains("-3")
                && e.contains("0.25 s")
                && e.contains("exchange_period_s"),
            "{e}"
        );
        let e = check_bounds(0.0, 900.0, 1.0).unwrap_err().to_string();
        assert!(e.contains("rotation.speed") && e.contains("900"), "{e}");
    }

    #[test]
    fn a_bit_far_off_the_rock_surface_stops_the_run_naming_the_boundary() {
        // 0.17 mm is the paper's static compression (48 kN on 300 MN/m): well inside
        assert!(check_bit(1.7e-4, 0.1).is_ok() && check_bit(-0.049, 0.1).is_ok());
        let e = check_bit(-0.2, 0.3).unwrap_err().to_string();
        assert!(
            e.contains("string.bit.displacement") && e.contains("0.3 s") && e.contains("k"),
            "{e}"
        );
    }
}
