"""Student copies and an nbgrader course, generated from the lecture notebooks.

The lecture notebooks ``notebooks/NN_topic.ipynb`` are the single source. One
module per idea, each the only home of its names:

- :mod:`flappy.exercises.notebooks`: finding, reading and writing notebooks;
- :mod:`flappy.exercises.strip`: the solution markers, the lecturer-only cells,
  and the student copy of one notebook;
- :mod:`flappy.exercises.leaks`: answer text or lecturer-only cells left in a copy;
- :mod:`flappy.exercises.answers`: complete definitions left in a copy or a
  release that their checker accepts (run in a child Python);
- :mod:`flappy.exercises.confine`: where each tool may write (never SRC, never
  through a symlink out of its folder), and the lectures misnamed or numbered alike;
- :mod:`flappy.exercises.sync`: ``notebooks/exercises/``, written and checked
  without ever losing a student's work;
- :mod:`flappy.exercises.manifest`: what the tool last generated there
  (``.generated.json``), and the backups ``--force`` makes (``.backup/``);
- :mod:`flappy.exercises.nbgrader_course`: the series as an nbgrader course;
- ``python -m flappy.exercises`` (:mod:`flappy.exercises.__main__`): the command line.
"""
