# results/ from the runs' own outputs (cleannav.results). Regenerate every file with
#   python recipes/report_results.py            (root: where the runs are; they live outside the work tree)
# Each input's digest is kept in results/digests/ and read when the input is gone (the runs of before 2026-12-17
# are digests recovered from the tables of 2f49583, without their reward or loss curves).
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
    Table I's training runs. `table1_<N>`: the paper's configuration #N (its layout, k_a and views; k_c 2, k_f +1;
    the random layout: the training world's own dirt for about the run's first 104 episodes, 13 a worker, then a new
    layout every 5 episodes of a worker) for the paper's 800 episodes, seed 0,
    by CleanNav's training recipe: half the episodes from a random free start, soft target tau 0.005 for one
    update of 32 per 16 frames, 8 env workers, prioritized replay, the paper's `bump=end`, FCRNO2 `cpu` L = 2 of
    seed 0 (`python recipes/train_d3qn.py experiment=table1_<N> perception.checkpoint=pretrained/table1_2.pt
    collector.frames_per_batch=16 collector.workers=8 optim.batch_size=32 target.tau=0.005 random_starts=0.5
    seed=0`); the paper's replay is uniform and its FCRNO2 ResNet-50. `cleannav_2_base`
    (`experiment=cleannav_2_base`): the same recipe for #2 at 400 episodes, 3 seeds. `cleannav_2`
    (`experiment=cleannav_2`): each seed's stage-1 robot fine-tuned for 92,080 frames with the stuck rule in
    training (100 steps within 1 m without dirt end an episode with -10) under the sliding contact model; its
    curve starts where the stage-1 robot's ended. `_ground_truth`: the simulator's depth and dirt instead of
    FCRNO2. `generalist` (`experiment=generalist perception.checkpoint=<the procedural FCRNO2>`, seed 0): the
    issue-13 preset, a new procedural room every 5 episodes, the stuck rule in training from the start, 1,500
    episodes, on the procedural FCRNO2 (`fcrno2_proc_13ep`, 13 epochs, fp32). `generalist_turn`
    (`experiment=generalist_turn`): cleannav_2's seed-1 robot fine-tuned in procedural rooms with the bumper turn
    in the loop, seed 1 twice by the same command: on an Intel Xeon (`gen_turn`) and on an AMD EPYC (`gen_turn2`,
    shipped as `pretrained/generalist.pt`); seeded, but not the same network across CPUs. Frames: at the end of each run's
    last finished episode. Minutes: training wall time on the machine named, as the run recorded it (`not
    recorded`: a run older than that record); some runs shared the cores with other jobs for part of their minutes,
    which `docs/notebook.md` gives run by run.
    `table1_3`, `table1_4` and `table1_8`: seeds 0 and 1 (seed 1 with `seed=1`). `table1_2_uniform`: #2 by the
    same recipe with the paper's uniform replay (`replay=uniform`). Replay `-`: a run whose digest was recovered
    from a table that had no replay column (prioritized, the recipe's default).
  table2: >-
    Table II: the test world, 3 runs each, the full protocol (100,000-step cap). The trained robots run greedy
    (a row named `eps=0.05`: a random action with probability 0.05 a step, the DQN evaluation convention) with
    the stuck rule (a run ends `stuck` after 300 steps within 1 m and no dirt); the blind baselines without
    it, as the paper's protocol. `contact`: where a step that touches an obstacle leaves the robot, `stop` (at
    its last free position) or `slide` (along the surface, as the paper's Gazebo robot scrapes along a wall).
    Rows are named by their files: `table1_2` and `cleannav` are the shipped policy files of cleannav_2_base's
    seeds 0 and 2, `ft_s<seed>_end_stuck` cleannav_2's seeds, `cn2_gt_s0` cleannav_2 with ground truth,
    `t1_<N>_s<seed>` Table I's `table1_<N>` of that seed (the paper's #N beside it below). Avg. steps and time
    are over finished runs; the wall time is on the machine each evaluation records (`machine` in table2.json;
    rows without it: the earlier 2-core CPU, before 2026-12-17).
  ablation: >-
    The FCRNO2 ablation (Section IV-C): the `cpu` FCRN (half-width ResNet-18, 160 x 128) with L = 1, 2, 3, 10
    task-specific blocks, and the two single-task networks, each trained 4 epochs (the paper: 150) at Adam lr
    5e-4 with bf16 autocast on the same 10,000 frames (half from procedural rooms, `collect_dataset.py
    procedural_rooms=0.5`); test split metrics, dirt spot recall at the spot false-positive rate. Minutes: wall
    time on an Intel Xeon (AVX512, AMX), 2 cores, torch 2 threads, 2026-12-18, the machine to itself. Run again
    there from a new collection of the same dataset, every metric in `fcrno2_ablation.json` is the same, to the
    last digit, as the run of before 2026-12-17 on the earlier 2-core CPU (the same frames, seed and steps).
  suite: >-
    The unseen-room benchmark (`python recipes/evaluate.py suite=unseen contact=slide max_steps=10000 runs=3
    workers=2 ...`, the command of each row in the README): 20 procedural rooms of seeds 1,000,000-1,000,019
    (training rooms' seeds are below 1,000,000) and the shipped test world, 3 runs a room, the full protocol capped at
    10,000 steps a run, the stuck rule for every policy, the blind floors too (300 steps within 1 m without dirt).
    Finished: the fraction of the 63 runs that visited every spot; steps / oracle: each run's steps over the
    map-knowing oracle's mean in the same room (a run that did not finish counts as infinitely long, so the median
    "did not finish" when half did not); bump events: the first step of each contact; [95 %]: the bootstrap interval
    over rooms, where the suite recorded one; who drove: each part's mean share of the steps (the network,
    `random`'s or `dirt_seeker`'s own choice, each scripted reflex, the guard's vetoes). The first rows, run at
    d26f368 (`dirt_seeker`'s again and the navigator's at 2149318, the same evaluation code; the rerun gave every
    figure of the first) on an AMD EPYC of 2 cores under the sliding contact model, one suite folder a row:
    `generalist reflex=explore`: the shipped `pretrained/generalist.pt` (the `generalist_turn` preset, seed 1, on
    the procedural FCRNO2), greedy, with the scripted `explore` reflexes (its own map from its FCRNO2's depth and
    dirt and its odometry, a frontier explorer that drives to the nearest spot it saw or floor it has not looked at
    when no dirt shows, a turn towards the way out on a press, and a guard over every action); `generalist`: the
    same robot alone (`reflexes=[none]`: every action its network's), run at 9875c57 (FCRNO2 folded for inference,
    which gave the `reflex=explore` row every run step for step as before); `dirt_seeker
    reflex=explore`: a scripted camera policy that pure-pursues the mean column of the dirt FCRNO2 shows and drives
    straight otherwise, with the same reflexes; `random reflex=explore`: uniformly random actions between the same
    reflexes; both see with the generalist's FCRNO2; `navigator`: the shipped `pretrained/navigator.pt` (the
    `navigator` preset after 100 of its 180 training minutes), greedy and alone (`reflexes=[none]`: every action its
    network's, no scripted source and no veto), seeing with the generalist's FCRNO2; `oracle`: the map-knowing
    planner. The rows below them are
    earlier robots, without intervals or shares (their suites are read from digests of before both):
    `gen_turn`: the first `generalist_turn` robot (seed 1 on an Intel Xeon; its checkpoint was lost with that
    machine), with the `explore` reflexes, with the bumper turn it was trained with (`reflex=turn`), and with the
    simulator's depth and dirt in place of its FCRNO2 (`perception=ground_truth`, an upper bound); `gen_s0`: the
    `generalist` preset, seed 0, on the same FCRNO2; `table1_2`: the shipped #2 (static layout, test world);
    `t1_5_s0`: Table I's #5 (random layouts in the test world); `bump_turn` and `random`: the blind floors. Each
    robot's route maps (first run in every room): `unseen_maps/`.
  heldout: >-
    The held-out unseen-room suite (`python recipes/evaluate.py suite=unseen unseen.first_seed=1000020
    max_steps=10000 ...`, the command in the README): 20 procedural rooms of seeds 1,000,020-1,000,039, which no
    setting of the `explore` reflexes was chosen on (they were tuned on training rooms 11-27 and 12 crowded ones of
    seeds 500,001-500,062, and watched on the benchmark's rooms 1,000,000-1,000,019), and the shipped test world;
    the benchmark's protocol, columns and step cap. `generalist`: the shipped `pretrained/generalist.pt` (the
    `generalist_turn` preset, seed 1, on the procedural FCRNO2), greedy, under the sliding contact model it
    trained in, run at 9273188; `reflex=explore`: with its own map beside the network (scripted, not learned); `perception=ground_truth`: the simulator's depth and dirt in place
    of its FCRNO2. Each robot's route maps (first run in every room): `unseen_maps_heldout/`.
  apartments: >-
    The apartments benchmark (`python recipes/evaluate.py suite=apartments contact=slide max_steps=10000 ...`, the
    command in the README): 20 homes of seeds 2,000,000-2,000,019 from `envs/apartments.py` (10-16 m a side, 2-4
    rooms split by interior walls with doorways, furniture against the walls and in the open; training apartments'
    seeds are below 1,000,000), 3 runs a home, capped at 10,000 steps a run, the stuck rule for every policy (300
    steps within 1 m without dirt), every policy under the sliding contact model. Finished, steps / oracle and bump
    events as in the unseen-room benchmark, each with its 95 % bootstrap interval over homes; who drove: each part's
    mean share of the steps (the network, `random`'s or `dirt_seeker`'s own choice, each scripted reflex, the
    guard's vetoes). `generalist`: the shipped `pretrained/generalist.pt`, greedy, its network alone;
    `reflex=explore`: with the scripted `explore` reflexes (its own map, a frontier explorer, the escape turn, the
    map guard); `dirt_seeker`: a scripted camera policy that pure-pursues the dirt FCRNO2 shows and drives straight
    otherwise; `random`: uniformly random actions; both see with the generalist's FCRNO2. Each robot's route maps
    (first run in every home): `apartments_maps/`.
training:               # Table I and Fig. 10: configuration -> its training runs, one a seed (a run
                        #   folder, its checkpoint, or a policy file: pretrained/table1_2.pt is seed 0, cleannav.pt 2)
  table1_2: ["${root}/t1_2_s0"]
  table1_2_uniform: ["${root}/t1_2_uniform_s0"]
  table1_3: ["${root}/t1_3_s0", "${root}/t1_3_s1"]
  table1_4: ["${root}/t1_4_s0", "${root}/t1_4_s1"]
  table1_5: ["${root}/t1_5_s0"]
  table1_6: ["${root}/t1_6_s0"]
  table1_7: ["${root}/t1_7_s0"]
  table1_8: ["${root}/t1_8_s0", "${root}/t1_8_s1"]
  cleannav_2_base: [pretrained/table1_2.pt, "${root}/t12_rs_tau5_w8_s1", pretrained/cleannav.pt]
  cleannav_2: ["${root}/ft_s0_end_stuck", "${root}/ft_s1_end_stuck", "${root}/ft_s2_end_stuck"]
  cleannav_2_base_ground_truth: ["${root}/cn2_base_gt_s0"]
  cleannav_2_ground_truth: ["${root}/cn2_gt_s0"]
  generalist: ["${root}/gen_s0"]
  generalist_turn: ["${root}/gen_turn", "${root}/gen_turn2"]   # seed 1 twice: on a Xeon (lost), on an EPYC (shipped)
evaluations:            # Table II: evaluation folders (each its results.json), rows in order
  - ${root}/table2_baselines
  - ${root}/eval_slide_baselines_nostuck
  - ${root}/eval_t12_s0
  - ${root}/eval_slide_t12
  - ${root}/eval_slide_ft_s1
  - ${root}/eval_slide_ft_s2
  - ${root}/eval_slide_cn2_gt_s0
  - ${root}/eval_slide_eps5
  - ${root}/eval_t1_s0
  - ${root}/eval_t1_4_s0
  - ${root}/eval_t1_2_s0
  - ${root}/eval_t1_5_s0
  - ${root}/eval_t1_6_s0
  - ${root}/eval_t1_7_s0
  - ${root}/eval_t1_2_uniform_s0
  - ${root}/eval_t1_8_s1
  - ${root}/eval_t1_3_s1
  - ${root}/eval_t1_4_s1
paper_rows:              # our row -> the paper's Table II row beside it (by name if not here)
  {t1_2_s0: table1_2, t1_2_uniform_s0: table1_2, t1_3_s0: table1_3, t1_4_s0: table1_4, t1_5_s0: table1_5,
   t1_6_s0: table1_6, t1_7_s0: table1_7, t1_8_s0: table1_8, t1_8_s1: table1_8,
   t1_3_s1: table1_3, t1_4_s1: table1_4}
figures:                # reward-curve pictures (file stem: {title, configurations}: Table I's configurations with
                        #   reward curves; null: one fig10_rewards of all)
  fig10_rewards:
    title: Table I (paper Fig. 10)
    configurations: [table1_2, table1_2_uniform, table1_3, table1_4, table1_5, table1_6, table1_7, table1_8]
  generalist_rewards: {title: "the generalist presets in procedural rooms", configurations: [generalist, generalist_turn]}
suites:                 # the unseen-room benchmark: suite folders (evaluate.py suite=unseen out=...), rows in order
  - ${root}/suites/unseen_gen_explore
  - ${root}/suites/unseen_gen_alone
  - ${root}/suites/unseen_dirt_seeker_explore
  - ${root}/suites/unseen_random_explore
  - ${root}/suites/unseen_navigator
  - ${root}/suite_gen_explore
  - ${root}/suite_gen_turn
  - ${root}/suite_gen_s0
  - ${root}/suite_floors
  - ${root}/suite_t1_5_s0
heldout_suites:         # the held-out suites (other rooms than `suites`'), compared among themselves
  - ${root}/suite_generalist_heldout
apartments_suites:      # the apartments benchmark's suite folders (evaluate.py suite=apartments out=...), rows in order
  - ${root}/suites/apartments_gen_explore
  - ${root}/suites/apartments_gen_alone
  - ${root}/suites/apartments_dirt_seeker_explore
  - ${root}/suites/apartments_random_explore
ablation: ${root}/ablate_4ep   # the FCRNO2 ablation's folder (recipes/ablate_fcrno2.py out=...)

hydra:
  run:
    dir: .
  output_subdir: null
