"""Code-generation backends (one subpackage per target language)."""
