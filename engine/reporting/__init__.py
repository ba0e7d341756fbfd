"""Headless reports: a job's self-contained HTML page (``job_report``) and its SVG plots."""

from engine.reporting.job_report import job_report_html, write_job_report

__all__ = ["job_report_html", "write_job_report"]
