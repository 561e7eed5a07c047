"""The 3D path follower distilled into a memoryless actor for SphereRoll3D-v2 (DAgger).

``python -m studies.distill3d --out DIR`` writes ``ppo_SphereRoll3D-v2_dt<dt>.pt`` and its
JSON, in the shipped agents' format (PPO's actor), ready for ``agents.train --init-from``.
"""
