"""Warnings of the generation layer."""


class CopiesWarning(UserWarning):
    """A fitted sampler would draw copies of its training codes.

    Issued by ``fit`` where every slot or pattern of a class's events is one
    sample's, so that no deviation is left to learn: the drawn codes are
    then those of training samples. More training samples, sparser codes or
    the settings its message names give the drawn samples deviations.
    ``warnings.simplefilter("error", CopiesWarning)`` makes such a fit fail.
    """
