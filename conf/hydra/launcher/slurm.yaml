# A Slurm cluster (hydra-submitit-launcher): one Slurm job per sweep job, submitted as an array.
# Set the partition (and account) for your cluster on the command line, e.g.
#   uwmarl-train -m hydra/launcher=slurm hydra.launcher.partition=cpu algorithm=masac,isac,sac,ppo seed=0,1,2
# Each job gets cpus_per_task cores and timeout_min minutes (submitit's default: 60) on one node;
# submitit's logs go to <sweep dir>/.submitit/<job id>/, each job's outputs to its own sweep
# subfolder as locally.
defaults:
  - submitit_slurm
cpus_per_task: 2         # cores per job (submitit's default requests none)
mem_gb: 8                # memory per job (submitit's default requests none)
array_parallelism: 64    # jobs of one array running at once (submitit's default: 256)
