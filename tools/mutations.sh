#!/usr/bin/env bash
# Issue 26: the physics mistakes that the suite used to miss, applied one at a time to the
# library; after each, the physics_* tests run and the mutation counts as caught when one of
# the tests named for it fails (other failures are listed too). Every edited file is restored
# from a copy afterwards, also on interrupt. Prints a table (markdown).
#
# Usage: tools/mutations.sh [name ...]    (no names: all)
# Run from anywhere inside the repository; builds with `nice -n 15` (debug test profile).
set -u
root=$(git -C "$(dirname "$0")" rev-parse --show-toplevel)
cd "$root" || exit 2
src=crates/tophammer/src
tests=(physics_string_statics physics_string_damping physics_motor_operating_point physics_coupled)

# name # file # perl statements (s///, separated by ;;) # tests that must fail (comma separated)
mutations=(
"static_correction_dropped#$src/drill_string/reduced.rs#s/\.then_some\(out\)/.then_some(out).filter(|_| false)/#truncated_string_settles_at_the_exact_static_strain_and_bit_force"
"rayleigh_alpha_beta_swapped#$src/drill_string/assembly.rs#s/rayleigh\.alpha_per_s \* m/rayleigh.SWAP * m/;;s/rayleigh\.beta_s \* k/rayleigh.alpha_per_s * k/;;s/rayleigh\.SWAP/rayleigh.beta_s/#modal_decay_rates_are_rayleigh_alpha_plus_beta_w2_over_two,a_released_mode_decays_freely_at_its_rayleigh_rate"
"motor_displacement_per_rad#$src/hydraulics/motor.rs#s/cm3_per_rev_to_m3_per_rad\(400\.0\)/400.0e-6/#default_motor_gives_344_n_m_at_54_bar_and_200_rpm_at_80_l_per_min,rotation_obeys_its_torque_balance_and_the_rock_law_at_the_operating_point"
"feed_force_sign_on_string#$src/simulator/stepper.rs#s/= f_perc \+ f_rock;/= f_perc - f_rock;/;;s/drill_axial_force_n: 0\.0 \+ f_rock,/drill_axial_force_n: 0.0 - f_rock,/#mean_bit_and_gauge_forces_equal_feed_thrust_plus_blow_impulse_times_rate,between_blows_the_gauge_reads_minus_the_feed_force_over_ea"
"orifice_turbulent_as_printed#$src/hydraulics/orifice.rs#s/cu \* dp\.signum\(\) \* a\.sqrt\(\)/cu * dp.signum() * a * a.sqrt()/#feed_cylinder_obeys_its_force_and_flow_balance_at_the_operating_point,rotation_obeys_its_torque_balance_and_the_rock_law_at_the_operating_point"
"orifice_laminar_factor_2_lost#$src/hydraulics/orifice.rs#s/cu \* dp \/ \(2\.0 \* self\.sqrt_p_tr\)/cu * dp \/ self.sqrt_p_tr/#feed_cylinder_obeys_its_force_and_flow_balance_at_the_operating_point"
"cylinder_areas_swapped#$src/hydraulics/cylinder.rs#s/area_a: q \* params\.bore/area_SWAP: q * params.bore/;;s/area_b: q \* \(params\.bore/area_a: q * (params.bore/;;s/area_SWAP/area_b/#feed_cylinder_obeys_its_force_and_flow_balance_at_the_operating_point"
"motor_torque_per_rev#$src/hydraulics/motor.rs#s/let torque = dp \* m\.displacement_m3_per_rad;/let torque = dp * m.displacement_m3_per_rad * 2.0 * std::f64::consts::PI;/#default_motor_gives_344_n_m_at_54_bar_and_200_rpm_at_80_l_per_min,rotation_obeys_its_torque_balance_and_the_rock_law_at_the_operating_point"
"eq30_motor_torque_sign#$src/rock/mod.rs#s/\(c2 \* omega \+ coulomb \* s\) \/ \(p\.a2_m \* p\.a4_per_m\)/-(c2 * omega + coulomb * s) \/ (p.a2_m * p.a4_per_m)/#rotation_obeys_its_torque_balance_and_the_rock_law_at_the_operating_point"
"wave_window_lead_late#$src/stress_wave.rs#s/let lead = xg \/ c - w \/ 8\.0;/let lead = xg \/ c + w \/ 8.0;/#first_blow_wave_energies_close_with_the_pulse_and_the_rock_work"
)

backup=$(mktemp -d)
restore() {
    for p in "$backup"/*.path; do
        [ -e "$p" ] && cp "${p%.path}" "$(cat "$p")"
    done
}
trap 'restore; rm -rf "$backup"' EXIT INT TERM

args=()
for t in "${tests[@]}"; do args+=(--test "$t"); done
run_tests() { nice -n 15 cargo test -q -p tophammer --no-fail-fast "${args[@]}" 2>&1; }
failed_in() {
    sed -n 's/^test \([a-z0-9_]*\) \.\.\. FAILED$/\1/p; s/^    \([a-z0-9_]*\)$/\1/p' | sort -u
}
# the message of the first test of $2 (comma separated) that failed in log $1
first_message() {
    local w
    IFS=',' read -ra want <<<"$2"
    for w in "${want[@]}"; do
        awk -v t="---- $w stdout ----" '$0 == t { on = 1; next }
            on && /panicked at/ { getline; print substr($0, 1, 110); exit }' <<<"$1" |
            grep . && return
    done
}

selected=("$@")
if [ ${#selected[@]} -eq 0 ]; then
    base=$(echo "$(run_tests | failed_in)")
    echo "baseline (no mutation): failing physics tests: ${base:-none}"
    echo
fi
echo "| mutation | must fail | result | physics tests that failed | first message of a must-fail test |"
echo "|---|---|---|---|---|"
for m in "${mutations[@]}"; do
    IFS='#' read -r name file subs expect <<<"$m"
    if [ ${#selected[@]} -gt 0 ] && [[ ! " ${selected[*]} " == *" $name "* ]]; then
        continue
    fi
    key=$(echo "$file" | tr '/' '_')
    cp "$file" "$backup/$key" && echo "$file" >"$backup/$key.path"
    perl -pi -e "$subs" "$file"
    if cmp -s "$file" "$backup/$key"; then
        cp "$backup/$key" "$file"
        echo "| $name | - | NOT APPLIED (pattern not found) | |"
        continue
    fi
    log=$(run_tests)
    cp "$backup/$key" "$file"
    if echo "$log" | grep -q "^error\(\[E[0-9]*\]\)\?: \(could not compile\|aborting\)"; then
        echo "| $name | $expect | BUILD FAILED | |"
        continue
    fi
    failed=$(failed_in <<<"$log")
    caught=MISSED
    IFS=',' read -ra want <<<"$expect"
    for w in "${want[@]}"; do
        echo "$failed" | grep -qx "$w" && caught=caught
    done
    msg=$(first_message "$log" "$expect" | tr '|' '/')
    echo "| $name | ${expect//,/, } | $caught | $(echo $failed | sed 's/ /, /g') | $msg |"
done
