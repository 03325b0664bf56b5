set terminal pngcairo noenhanced size 900,600 font 'Sans,10'
set output "results/mt10-study/report/agreement_share_mt10_near-optimal_by_masks_eta_max.png"
set title "share of pruned entries decided by the agreement A, mt10 / near-optimal, by masks.eta_max"
set xlabel "step"
set ylabel "share of the prune set"
set key below center horizontal Left reverse samplen 2 width 1
set lmargin at screen 0.09
set rmargin at screen 0.97
set grid
plot "results/mt10-study/report/agreement_share_mt10_near-optimal_by_masks_eta_max.dat" index 0 using 1:4:5 with filledcurves fs transparent solid 0.12 noborder lc rgb "#E69F00" notitle, "results/mt10-study/report/agreement_share_mt10_near-optimal_by_masks_eta_max.dat" index 0 using 1:2 with lines lw 2 lc rgb "#E69F00" title "harmodt-f [masks.eta_max=2500]", "results/mt10-study/report/agreement_share_mt10_near-optimal_by_masks_eta_max.dat" index 1 using 1:4:5 with filledcurves fs transparent solid 0.12 noborder lc rgb "#56B4E9" notitle, "results/mt10-study/report/agreement_share_mt10_near-optimal_by_masks_eta_max.dat" index 1 using 1:2 with lines lw 2 lc rgb "#56B4E9" title "harmodt-f [masks.eta_max=100]", "results/mt10-study/report/agreement_share_mt10_near-optimal_by_masks_eta_max.dat" index 2 using 1:4:5 with filledcurves fs transparent solid 0.12 noborder lc rgb "#009E73" notitle, "results/mt10-study/report/agreement_share_mt10_near-optimal_by_masks_eta_max.dat" index 2 using 1:2 with lines lw 2 lc rgb "#009E73" title "harmodt-f [masks.eta_max=500]"
