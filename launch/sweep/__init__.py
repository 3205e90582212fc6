"""The sweep machinery: a config's jobs, where they run, the workdir that
keeps them, and how a stop resumes."""
