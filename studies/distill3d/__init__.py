"""The 3D path follower distilled into an actor for SphereRoll3D-v2 (DAgger).

``python -m studies.distill3d --out DIR`` writes ``ppo_SphereRoll3D-v2_dt<dt>.pt`` and its
JSON in the shipped agents' format (PPO's actor; with ``--lstm N`` an LSTM actor,
``recurrent_ppo_*``), ready for ``agents.train --init-from``; ``--init-from AGENT.pt`` refines
an existing agent instead (:mod:`studies.distill3d.cli`).
"""
