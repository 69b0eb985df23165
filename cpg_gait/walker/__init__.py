"""The physical client: the references drive dm_control's planar walker in MuJoCo."""
