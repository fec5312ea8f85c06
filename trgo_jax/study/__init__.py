"""The run folder of a study: integrity of its files, its lock, and stopping on a signal.

- ``integrity``: atomic writes that record each file's SHA-256 in its folder's ``SHA256SUMS``,
  verification ("finished" means verified, not present) and the ``quarantine/`` of files that
  fail it;
- ``lock``: one kernel-locked file per sweep process in ``locks/`` (PID, host, start time,
  shard), so that two sweeps never compute into one folder unless they are disjoint shards;
- ``stop``: SIGINT / SIGTERM / SIGHUP request a graceful stop from the first line of a program
  on; a second signal exits at once.

Nothing here imports JAX: ``stop.install()`` must run before JAX starts.
"""
