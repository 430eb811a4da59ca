# results/ from the runs' own outputs (cleannav.results). Regenerate every file with
#   python recipes/report_results.py            (root: where the runs are; they live outside the work tree)
defaults:
  - report_results_schema
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

root: ~/cleannav-runs
out: results
window: 50              # episodes in Fig. 10's moving mean
captions:
  table1: >-
    Table I's training runs. Configuration #2 trained by the protocol issue's recipe (half the episodes from a
    random free start, soft target tau 0.005 for one update of 32 per 16 frames, 8 env workers, prioritized
    replay, FCRNO2 `cpu` L = 2): 400 episodes, not the paper's 800; the paper's replay is uniform and its FCRNO2
    ResNet-50. `_continue`: training episodes go on after a contact, -10 on every contact step (`bump=continue`),
    on a frame budget (76,240 frames, 152 episodes of 500 steps); `_bumper_continue` also feeds D3QNI2 the
    bumper (`model.views=[depth,dirt,bumper]`), on the frames of a full 800-episode #2 run (149,824). Minutes:
    training wall time on the 2-core CPU.
  table2: >-
    Table II: the test world, 3 runs each, the full protocol (100,000-step cap). The trained robots run with the
    stuck rule (a run ends `stuck` after 300 steps within 1 m and no dirt), greedy and with the scripted `walk`
    reflex (`reflex=walk`, not learned); the blind baselines without it, as the paper's protocol. Avg. steps
    and time are over finished runs.
  ablation: >-
    The FCRNO2 ablation (Section IV-C): the `cpu` FCRN (half-width ResNet-18, 160 x 128) with L = 1, 2, 3, 10
    task-specific blocks, and the two single-task networks, each trained 4 epochs (the paper: 150) at Adam lr
    5e-4 with bf16 autocast on the same 10,000 frames (half from procedural rooms, `collect_dataset.py
    procedural_rooms=0.5`); test split metrics, dirt spot recall at the spot false-positive rate. Minutes: wall
    time on the 2-core CPU (L1's includes a share lost to tests run beside it).
training:               # Table I and Fig. 10: configuration -> its training runs, one a seed (a run
                        #   folder, its checkpoint, or a policy file: pretrained/table1_2.pt is seed 0)
  table1_2: [pretrained/table1_2.pt, "${root}/t12_rs_tau5_w8_s1", "${root}/t12_rs_tau5_w8_s2"]
  table1_2_ground_truth: ["${root}/t12_rs_tau5_w8_gt_s0"]
  table1_2_continue: ["${root}/t12_cont_rs_tau5_w8_s0"]
  table1_2_bumper_continue: ["${root}/t12_bumper_s0"]
evaluations:            # Table II: evaluation folders (each its results.json), rows in order
  - ${root}/table2_baselines
  - ${root}/table2_recipe
  - ${root}/eval_cont_152ep
  - ${root}/eval_t12_bumper_s0
ablation: ${root}/ablate_4ep   # the FCRNO2 ablation's folder (recipes/ablate_fcrno2.py out=...)

hydra:
  run:
    dir: .
  output_subdir: null
