set terminal pngcairo noenhanced size 900,600 font 'Sans,10'
set output "/work/main/results/mt10-axes/report-defaults/soft_density_mt10_near-optimal_by_masks_score.png"
set title "soft masks: effective density sum_j m_ij / n (mean over tasks), mt10 / near-optimal, by masks.score"
set xlabel "step"
set ylabel "density"
set key below center horizontal Left reverse samplen 2 width 1
set lmargin at screen 0.09
set rmargin at screen 0.97
set grid
plot "/work/main/results/mt10-axes/report-defaults/soft_density_mt10_near-optimal_by_masks_score.dat" index 0 using 1:4:5 with filledcurves fs transparent solid 0.12 noborder lc rgb "#009E73" notitle, "/work/main/results/mt10-axes/report-defaults/soft_density_mt10_near-optimal_by_masks_score.dat" index 0 using 1:2 with lines lw 2 lc rgb "#009E73" title "harmodt-s [score=normalized]"
