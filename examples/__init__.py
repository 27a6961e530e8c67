"""The example files shapeverify ships (claim files, scenarios with user laws, a planner
instance and the API tour); `shapeverify examples DIR` copies them into DIR."""
