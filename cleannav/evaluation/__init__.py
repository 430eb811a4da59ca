"""Stage 5, the test protocol (Sections IV-E to IV-H): runs and averages, the policies, the oracle's planner."""
