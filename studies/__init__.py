"""Study modules, installed as ``sphlab.studies``; each module follows :class:`sphlab.study.Study`."""
