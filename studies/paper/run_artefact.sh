#!/usr/bin/env bash
# Issue 14 run 3: studies/paper/artefact_box.toml and its paper-numerics variants, one after the other, each into
# output/paper/artefact/<variant>/. Re-running continues: a finished variant (summary.json) is skipped, an
# interrupted one is resumed from its checkpoint. Run from the repository root:
#   bash studies/paper/run_artefact.sh [SEDEM_BINARY]      (default build/sedem; about 15-30 min per variant)
set -u
sedem=${1:-build/sedem}
file=studies/paper/artefact_box.toml
out=output/paper/artefact
paper="--set contact.switch_band=0 --set contact.chatter_guard=0 --set contact.friction_model=regularized --set contact.regularization_velocity=1e-6 --set contact.hertz=paper"
# name | overrides
variants=(
  "reference|"
  "literal_switch|--set contact.switch_band=0 --set contact.chatter_guard=0"
  "sign_law|--set contact.friction_model=regularized --set contact.regularization_velocity=1e-6"
  "paper_numerics|$paper"
  "paper_dt_2.2e-8|$paper --set time_step.mode=fixed --set time_step.value=2.2e-8"
  "paper_dt_6.5e-8|$paper --set time_step.mode=fixed --set time_step.value=6.5e-8"
  "paper_rule_0.1|$paper --set time_step.mode=paper --set time_step.paper_factor=0.1"
  "paper_rule_0.3|$paper --set time_step.mode=paper --set time_step.paper_factor=0.3"
)
mkdir -p "$out"
for v in "${variants[@]}"; do
  name=${v%%|*}
  sets=${v#*|}
  dir=$out/$name
  if [ -f "$dir/summary.json" ]; then echo "run_artefact: $name done"; continue; fi
  echo "run_artefact: $name ($(date +%T))"
  if [ -f "$dir/checkpoint.h5" ]; then
    "$sedem" resume "$dir" --threads 1 --quiet || echo "run_artefact: $name ended with status $?"
  else
    # shellcheck disable=SC2086
    "$sedem" run "$file" $sets --threads 1 --quiet --output "$dir" --force || echo "run_artefact: $name ended with status $?"
  fi
done
