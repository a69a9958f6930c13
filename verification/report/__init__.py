"""The verification report: ``compute`` saves results, ``build`` renders them to HTML."""
