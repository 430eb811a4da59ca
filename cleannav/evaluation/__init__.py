"""Stage 5, the test protocol (Sections IV-E to IV-H): runs, the policies, the unseen-room suite, a sweep's
aggregate."""
