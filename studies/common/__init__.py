"""What the studies share: the policy table, the episodes and their metrics, report writing
and figures."""
