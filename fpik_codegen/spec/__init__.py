"""Reading arm descriptions (DH arm files, URDFs) into the chain model ``ArmSpec``."""
