"""The digital twin: a robot on the CMM whose true geometry and effects the
estimators never see, giving probe points as a CMM would.
"""
